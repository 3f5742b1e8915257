import os
from pathlib import Path

import pytest

VALIDATION = Path(os.environ.get(
    "RUNUP_VALIDATION_DIR", Path(__file__).resolve().parents[3] / "shared" / "validation"))


@pytest.fixture(scope="session")
def validation_dir() -> Path:
    if not VALIDATION.is_dir():
        pytest.fail(f"validation data not found at {VALIDATION} (shared/ beside the checkout)")
    return VALIDATION


def tank(dim: int, *, width: float = 0.1, depth: float = 0.05, dx: float = 0.005,
         duration: float = 0.1, **extra) -> dict:
    size = [width] * (dim - 1)
    scene = {
        "version": 1, "name": f"tank-{dim}d", "dimensions": dim,
        "domain": {"min": [0.0] * dim, "max": size + [2 * depth]},
        "fluid": {"boxes": [{"min": [0.0] * dim, "max": size + [depth]}]},
        "dx": dx, "duration": duration, "time_step": {"cfl": 0.25, "max": 0.005},
        "alpha": 0.0, "outputs": {"frames": [0.0, duration], "images": False},
    }
    scene.update(extra)
    return scene
