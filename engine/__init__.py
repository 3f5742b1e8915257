"""Runup's numerical engine: relaxed-incompressibility ISPH (see docs/method.md).

Use it alone from Python:

    from engine import run, load_scene
    result = run(load_scene(open("scene.json").read()), out_dir="out")
"""

import os

# An OpenMP runtime left to busy-wait made 2-thread runs ~25x slower on shared vCPUs; must be
# set before Numba's threading layer starts (see docs/performance.md).
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from engine.errors import Cancelled, SceneError, SimulationError, TerrainError  # noqa: E402
from engine.scene import Scene, load_scene  # noqa: E402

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
