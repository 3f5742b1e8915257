"""Runup's numerical engine: relaxed-incompressibility ISPH (see docs/method.md).

Use it alone from Python:

    from engine import run, load_scene
    result = run(load_scene(open("scene.json").read()), out_dir="out")
"""

from engine.errors import Cancelled, SceneError, SimulationError, TerrainError
from engine.scene import Scene, load_scene

__version__ = "0.1.0"

__all__ = [
    "Cancelled",
    "SceneError",
    "SimulationError",
    "TerrainError",
    "Scene",
    "load_scene",
    "run",
    "__version__",
]


def run(*args, **kwargs):  # noqa: ANN002, ANN003 - thin lazy re-export, see engine.runner.run
    """Run a scene; see `engine.runner.run`. Imported lazily so that `import engine` does not
    pull in Numba."""
    from engine.runner import run as _run

    return _run(*args, **kwargs)
