"""Martin & Moyce (1952) dam break, n^2 = 2: surge-front position against time.

Column width a = 0.05715 m, height 2a, in a tank 6a long and 3a high (longer than the
laboratory's reach of the data, Z <= 4.1, so the far wall plays no part for T <= 3).
T = t sqrt(2 g / a), Z = x_front / a.

The front is the largest x of a fluid particle with at least two other fluid particles within
1.5 dx (an isolated spray droplet ahead of the surge is not the front). The laboratory gate
took a finite time to open; the simulated T is shifted by TIME_SHIFT = 0.15 (within the
0.1-0.2 used in published comparisons, see shared/validation/README.md), a fixed value, not
fitted per run.

That front counts a tongue of any thickness from about two spacings up, so it moves with dx.
`layer_front` is a diagnostic that does not: the largest x where the water is at least a given
depth (in metres), for telling how much of a lead over the laboratory is a thin tongue.

The same experiment's residual column (Table 6: the water height H = h / 2a at the back wall
against tau = t sqrt(g/a) = T / sqrt 2) is a second measure over the same T <= 3, on the same
shifted clock. The height at the wall is the top of the fluid within dx of it, plus dx / 2.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from engine.scene import Scene

A = 0.05715
G = 9.81
TIME_SHIFT = 0.15
T_MAX = 3.0


def scene(width_over_dx: int, *, alpha: float | str = 0.0, h_over_dx: float = 1.2,
          rtol: float = 1e-6, wall_friction: dict | None = None) -> Scene:
    """wall_friction: the wall_friction effect's settings ({} for its defaults), None for
    free-slip walls."""
    t_end = (T_MAX + 0.2) / math.sqrt(2 * G / A)
    return Scene.model_validate({
        "version": 1, "name": f"dam-break-mm-{width_over_dx}", "dimensions": 2,
        "domain": {"min": [0, 0], "max": [6 * A, 3 * A]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [A, 2 * A]}]},
        "dx": A / width_over_dx, "h_over_dx": h_over_dx, "duration": t_end,
        "time_step": {"cfl": 0.25, "max": 0.001}, "alpha": alpha,
        "effects": {"viscosity": {"model": "laminar", "nu": 1e-6},
                    **({"wall_friction": wall_friction} if wall_friction is not None else {})},
        "solver": {"rtol": rtol},
        "outputs": {"frames": [], "images": False},
    })


def front(position: np.ndarray, dx: float) -> float:
    tree = cKDTree(position)
    counts = np.array([len(n) for n in tree.query_ball_point(position, 1.5 * dx)])
    return float(position[counts >= 3, 0].max())


def layer_front(position: np.ndarray, dx: float, depth: float) -> float:
    """The far edge of the last dx-wide column whose water (its top fluid particle + dx / 2)
    is at least `depth` deep; 0 if none is."""
    columns = np.floor(position[:, 0] / dx).astype(np.int64)
    top = np.full(columns.max() + 1, -np.inf)
    np.maximum.at(top, columns, position[:, 1] + 0.5 * dx)
    deep = np.flatnonzero(top >= depth)
    return float((deep.max() + 1) * dx) if deep.size else 0.0


def residual_height(position: np.ndarray, dx: float) -> float:
    at_wall = position[position[:, 0] < dx]
    return float(at_wall[:, 1].max()) + 0.5 * dx if len(at_wall) else 0.0


def reference(validation_dir: Path) -> np.ndarray:
    """Table 2: (T, Z) for T <= T_MAX."""
    data = np.loadtxt(validation_dir / "dam_break" / "MartinMoyce1952_n2eq2_Table2_surge_front.csv",
                      delimiter=",", comments="#", skiprows=5)
    return data[data[:, 0] <= T_MAX]


def height_reference(validation_dir: Path) -> np.ndarray:
    """Table 6: (tau, H) over the same T <= T_MAX."""
    path = validation_dir / "dam_break" / "MartinMoyce1952_n2eq2_Table6_residual_height.csv"
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=4)
    return data[data[:, 0] * math.sqrt(2) <= T_MAX]


def laboratory_clock(times: np.ndarray) -> np.ndarray:
    """T of the laboratory for simulated times t: t sqrt(2g/a) + TIME_SHIFT (tau = T / sqrt 2)."""
    return times * math.sqrt(2 * G / A) + TIME_SHIFT


def front_at_reference(times: np.ndarray, fronts: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Z_sim at the reference times T."""
    return np.interp(ref[:, 0], laboratory_clock(times), fronts / A)


def height_at_reference(times: np.ndarray, heights: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """H_sim at the reference times tau, on the front's shifted clock."""
    return np.interp(ref[:, 0], laboratory_clock(times) / math.sqrt(2), heights / (2 * A))


def rms_error(times: np.ndarray, fronts: np.ndarray, ref: np.ndarray) -> float:
    """RMS of Z_sim(T) - Z_ref(T) at the reference times."""
    return _rms(front_at_reference(times, fronts, ref), ref)


def height_rms_error(times: np.ndarray, heights: np.ndarray, ref: np.ndarray) -> float:
    """RMS of H_sim(tau) - H_ref(tau) at the reference times."""
    return _rms(height_at_reference(times, heights, ref), ref)


def _rms(simulated: np.ndarray, ref: np.ndarray) -> float:
    return float(np.sqrt(np.mean((simulated - ref[:, 1]) ** 2)))
