"""A solitary wave running up a plane 1:19.85 beach (Synolakis 1987; NTHMP benchmark 4): the
maximum run-up against the laboratory runs.

Scene (2-D, laboratory scale): still water DEPTH deep over a flat bed FLAT depths long, then
the beach rising 1 in COT_BETA to the still shoreline and on as dry ground. The wave of height
H = H_OVER_D d enters through the inflow effect at -x (a solitary wave, its crest at the side
at the crest time: eta(0) = 2.7 % of H, so the piston starts almost at rest). The beach is a
staircase of obstacle boxes one spacing high, each step's edge where the plane reaches its
mid-height, so the steps straddle the plane. The run ends RUNUP_WINDOW after the crest's
long-wave arrival at the shoreline (the time of the flat plus 2 cot(beta) sqrt(d/g) up the
slope; the breaking wave arrives earlier).

Run-up R: the highest point of the plane under the landward front of the water (the largest x
of a fluid particle with two others within 1.5 dx, engine.validation.dam_break.front) over
the run, above the still level. Reference: the laboratory runs of
shared/validation/solitary_beach/BP04_Synolakis1987_Lab_runup.txt within LAB_WINDOW of H/d, a
least-squares line through them evaluated at H/d: R_lab / d = 0.543 at H/d = 0.3.

Why H/d = 0.3 (a breaking wave, the benchmark's second case) and not a non-breaking one
against the run-up law R/d = 2.831 sqrt(cot beta) (H/d)^(5/4): the largest non-breaking wave
(H/d = 0.045) runs up 0.25 d by the law and 0.16 d in the laboratory, 1.6 spacings at d/dx =
10 and 3 at 20; at those spacings it did not move the front off the still shoreline (d/dx =
10, H/d = 0.04, measured). H/d = 0.3 runs up 5.4 spacings at d/dx = 10.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from engine.effects.inflow import solitary_wave
from engine.scene import Scene

DEPTH = 0.3  # m, the laboratory's depths were 20-38 cm
H_OVER_D = 0.3
COT_BETA = 19.85
FLAT = 2.0  # depths of flat bed between the inflow side and the toe of the beach
CREST_SECH = 2.5  # k c t0: the crest reaches the side at t0 = CREST_SECH / (k c)
RUNUP_WINDOW = 3.0  # s after the crest's arrival at the shoreline
LAB_WINDOW = 0.03  # of H/d: the laboratory runs fitted around H_OVER_D
G = 9.81
RUNUP_SCALE = 0.55  # R/d of the laboratory near H/d = 0.3: sizes the dry beach


def laboratory(validation_dir: Path, h_over_d: float = H_OVER_D) -> float:
    """R/d of the laboratory at h_over_d: a straight line through the runs within LAB_WINDOW
    of it (least squares), evaluated there."""
    data = np.loadtxt(validation_dir / "solitary_beach" / "BP04_Synolakis1987_Lab_runup.txt",
                      comments="#")
    near = data[np.abs(data[:, 0] - h_over_d) <= LAB_WINDOW + 1e-12]
    slope, intercept = np.polyfit(near[:, 0], near[:, 1], 1)
    return float(slope * h_over_d + intercept)


def crest_time() -> float:
    c, k = solitary_wave(H_OVER_D * DEPTH, DEPTH, G)
    return CREST_SECH / (k * c)


def toe() -> float:
    return FLAT * DEPTH


def shoreline() -> float:
    return toe() + COT_BETA * DEPTH


def bed(x: float) -> float:
    """Height of the plane beach at x (0 on the flat)."""
    return max(0.0, (x - toe()) / COT_BETA)


def scene(depth_over_dx: int, *, alpha: float | str = 0.0, h_over_dx: float = 1.0,
          rtol: float = 1e-6, duration: float | None = None) -> Scene:
    d, dx = DEPTH, DEPTH / depth_over_dx
    r_lab = RUNUP_SCALE * d
    end = shoreline() + 2.0 * r_lab * COT_BETA  # dry beach to twice the laboratory's run-up
    top = max(d * (1.0 + 3.0 * H_OVER_D), bed(end) + 0.5 * d)
    # Step k (top at (k + 1) dx) starts where the plane reaches (k + 1/2) dx.
    starts = toe() + (np.arange(math.ceil(bed(end) / dx) + 1) + 0.5) * dx * COT_BETA
    beach = [{"min": [float(x), 0.0], "max": [end, (k + 1) * dx]}
             for k, x in enumerate(starts) if x < end - dx]
    arrival = (crest_time() + FLAT * d / math.sqrt(G * d)
               + 2.0 * COT_BETA * math.sqrt(d / G))
    return Scene.model_validate({
        "version": 1, "name": f"solitary-beach-{depth_over_dx}", "dimensions": 2,
        "domain": {"min": [0, 0], "max": [end, top]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [shoreline(), d]}]},
        "obstacles": {"boxes": beach},
        "still_water_level": d,
        "dx": dx, "h_over_dx": h_over_dx,
        "duration": duration if duration is not None else arrival + RUNUP_WINDOW,
        "time_step": {"cfl": 0.25, "max": 0.005}, "alpha": alpha,
        "solver": {"rtol": rtol},
        "effects": {"viscosity": {"model": "laminar", "nu": 1e-6},
                    "inflow": {"side": "-x", "solitary": {"amplitude": H_OVER_D * d,
                                                          "depth": d,
                                                          "crest_time": crest_time()}}},
        "outputs": {"frames": [], "images": False},
    })


def runup(fronts: np.ndarray) -> float:
    """R (m) from the landward fronts x of a run: the plane's height under the furthest one,
    above the still level."""
    return bed(float(np.max(fronts))) - DEPTH if fronts.size else math.nan
