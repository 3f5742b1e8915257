"""Runup's numerical engine: relaxed-incompressibility ISPH (see docs/method.md).

Use it alone from Python:

    from engine import run, load_scene
    result = run(load_scene(open("scene.json").read()), out_dir="out")
"""

import hashlib
import os
import sys
from pathlib import Path

# An OpenMP runtime left to busy-wait made 2-thread runs ~25x slower on shared vCPUs; must be
# set before Numba's threading layer starts (see docs/performance.md).
os.environ.setdefault("OMP_WAIT_POLICY", "passive")
# OpenBLAS's own thread pool (numpy's vector operations in the PPE's CG) next to Numba's made
# every BLAS call wait for a vCPU: with one BLAS thread the PPE solve took 0.15 s instead of
# 0.49 s a step (1e5 block) and 0.80 s instead of 2.10 s (3-D dam break), docs/performance.md.
# The variable works when the engine is imported before numpy (the CLI, the worker's job
# process); a program that loaded numpy first gets the limit through threadpoolctl (a script
# importing numpy first ran Monai with a second OpenBLAS thread busy on the other vCPU).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if "numpy" in sys.modules and os.environ["OPENBLAS_NUM_THREADS"] == "1":
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


def _numba_cache_dir() -> str:
    """Numba's cache is keyed by each function's own file, so a kernel that inlines a helper
    from another module keeps a stale compiled copy when only the helper changes. Keying the
    cache directory by a hash of all engine sources makes any change recompile everything."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.read_bytes())
    base = os.environ.get("RUNUP_CACHE_DIR", str(Path.home() / ".cache" / "runup"))
    return str(Path(base) / "numba" / digest.hexdigest()[:16])


os.environ.setdefault("NUMBA_CACHE_DIR", _numba_cache_dir())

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
