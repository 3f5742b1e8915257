"""The cost law fitted to the accuracy ladder's runs, and the error bands measured by it.

    wall_s = c_run + c_particle * N + c_amg_setup * N * amg + c_step * steps
             + steps * N * (c_particle_step + c_amg * amg + c_flow_amg * flowing * amg
                            + sum_k c_k * effect_k)
             + c_flow * steps * N**q * flowing * (1 - amg)

per dimension (2-D and 3-D have their own c's, q is shared): N is the number of particles in
a step (fluid plus the active walls, engine.active); c_particle is the once-a-run cost per
particle (building the model, the first PPE solves, the output files) and c_amg_setup the
extra once-a-run cost per particle of an AMG run (the first hierarchy setups of the start,
before the hierarchy is reused: measured apart since the still-water cost rungs are run at two
durations, benchmarks/cost_rungs.py); `amg` is 1 when the
PPE is solved with AMG (solver "amg", or "auto" from engine.ppe.solve.AUTO_AMG_THRESHOLD
rows: each hierarchy rebuild, at re-orderings and when it goes stale, costs a setup);
`flowing` is 1 for a scene whose water is not at rest: its PPE needs more iterations a step,
with Jacobi CG more the finer the scene (iterations grow with the resolution, hence the
exponent q), with AMG about as many at any size but with hierarchy rebuilds; effect_k is 1
for each opt-in effect the scene enables. The c's are fitted by non-negative least squares on
the relative error (every run weighs the same, whatever its size), q by a scan.
`alpha_auto_s` is the measured cost of the alpha = "auto" calibration (engine.alpha, once per
dx/dt/h; cached afterwards).

The model lives in service/cost_model.json (written by `runup bench accuracy --model`) with
the engine commit it was measured on.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

MODEL_PATH = Path(__file__).with_name("cost_model.json")
BASE_TERMS = ("run", "particle", "amg_setup", "step", "particle_step", "amg", "flow", "flow_amg")
EXPONENTS = tuple(round(1.0 + 0.01 * k, 2) for k in range(101))  # 1.0 .. 2.0


@dataclass(frozen=True)
class CostRow:
    """One measured run: what the law sees, and the wall seconds it took."""

    dimensions: int
    particles: float  # fluid + active walls, mean over the steps
    steps: float
    wall_s: float
    flowing: bool = False
    effects: tuple[str, ...] = ()
    amg: bool = False
    # report.json's first-step time (`compile_s`); when every row of a dimension has it, the
    # once-a-run terms are fitted to the first step's excess over the run's mean step
    first_step_s: float | None = None


ONCE_TERMS = ("run", "particle", "amg_setup")


@dataclass
class CostModel:
    exponent: float  # q of the flow term
    coefficients: dict[str, dict[str, float]]  # "2" / "3" -> term -> seconds
    alpha_auto_s: dict[str, float] = field(default_factory=dict)
    fit: dict = field(default_factory=dict)  # residuals, rows, engine commit...
    error_bands: dict = field(default_factory=dict)  # case -> ladder points (error_band())

    def predict(self, dimensions: int, particles: float, steps: float, *, flowing: bool = False,
                effects: Iterable[str] = (), amg: bool = False,
                alpha_auto: bool = False) -> float:
        coef = self.coefficients[str(dimensions)]
        terms = _terms(particles, steps, flowing, effects, amg, self.exponent)
        wall = sum(coef.get(k, 0.0) * v for k, v in terms.items())
        if alpha_auto:
            wall += self.alpha_auto_s.get(str(dimensions), 0.0)
        return float(wall)

    def unmeasured_effects(self, dimensions: int, effects: Iterable[str]) -> list[str]:
        known = self.coefficients[str(dimensions)]
        return sorted(e for e in effects if f"effect:{e}" not in known)

    def to_json(self) -> dict:
        return {"law": "wall_s = c_run + c_particle N + c_amg_setup N amg + c_step steps"
                       " + steps N (c_particle_step"
                       " + c_amg amg + c_flow_amg flowing amg + sum_k c_effect:k) + c_flow "
                       "steps N^q flowing (1 - amg) (q = exponent)",
                "exponent": self.exponent, "coefficients": self.coefficients,
                "alpha_auto_s": self.alpha_auto_s, "fit": self.fit,
                "error_bands": self.error_bands}

    @classmethod
    def from_json(cls, data: dict) -> CostModel:
        return cls(exponent=float(data["exponent"]), coefficients=data["coefficients"],
                   alpha_auto_s=data.get("alpha_auto_s", {}), fit=data.get("fit", {}),
                   error_bands=data.get("error_bands", {}))


def _terms(particles: float, steps: float, flowing: bool, effects: Iterable[str], amg: bool,
           exponent: float) -> dict[str, float]:
    n = max(particles, 1.0)
    work = steps * n
    terms = {"run": 1.0, "particle": n, "amg_setup": n if amg else 0.0, "step": float(steps),
             "particle_step": work,
             "amg": work if amg else 0.0,
             "flow": steps * n**exponent if flowing and not amg else 0.0,
             "flow_amg": work if flowing and amg else 0.0}
    terms.update({f"effect:{e}": work for e in effects})
    return terms


def _design(rows: Sequence[CostRow], exponent: float, names: list[str]) -> np.ndarray:
    x = np.zeros((len(rows), len(names)))
    for i, r in enumerate(rows):
        t = _terms(r.particles, r.steps, r.flowing, r.effects, r.amg, exponent)
        x[i] = [t.get(n, 0.0) for n in names]
    return x


def _nnls_scaled(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """NNLS with the used columns scaled to O(1) (well conditioned over 10 orders of
    magnitude); unused (all-zero) columns get 0."""
    out = np.zeros(a.shape[1])
    used = np.any(a != 0, axis=0)
    if not used.any():
        return out
    scale = np.abs(a[:, used]).max(axis=0)
    sol, _ = nnls(a[:, used] / scale, b)
    out[used] = sol / scale
    return out


def _fit_dimension(rows: Sequence[CostRow], exponent: float) -> tuple[dict[str, float], float]:
    """NNLS on relative residuals; returns coefficients and the sum of squared residuals.

    With first-step times on every row, the once-a-run terms (ONCE_TERMS) are fitted first,
    in seconds, to the first step's excess over the run's mean step (what a run pays once:
    the model build, the cold PPE solve, the first AMG setup), and the other terms then to
    the rest of the wall time; otherwise all terms together to the wall time."""
    effects = sorted({e for r in rows for e in r.effects})
    names = list(BASE_TERMS) + [f"effect:{e}" for e in effects]
    x = _design(rows, exponent, names)
    y = np.array([r.wall_s for r in rows])
    coef = dict.fromkeys(names, 0.0)
    once = np.array([n in ONCE_TERMS for n in names])
    if all(r.first_step_s is not None for r in rows):
        excess = np.array([max(float(r.first_step_s) - r.wall_s / max(r.steps, 1.0), 0.0)
                           for r in rows])
        b_once = _nnls_scaled(x[:, once], excess)
        rest = y - x[:, once] @ b_once
        b_rest = _nnls_scaled(x[:, ~once] / y[:, None], rest / y)
        values = np.zeros(len(names))
        values[once], values[~once] = b_once, b_rest
    else:
        values = _nnls_scaled(x / y[:, None], np.ones(len(rows)))
    for name, value in zip(names, values, strict=True):
        coef[name] = float(value)
    rel = x @ np.array([coef[n] for n in names]) / y - 1.0
    return coef, float(np.sum(rel**2))


def fit(rows: Sequence[CostRow], exponents: Sequence[float] = EXPONENTS) -> CostModel:
    """The law's coefficients for the rows (each dimension on its own c's, one shared q)."""
    dims = sorted({r.dimensions for r in rows})
    best: tuple[float, float, dict] | None = None
    for p in exponents:
        total, coefs = 0.0, {}
        for d in dims:
            coefs[str(d)], ss = _fit_dimension([r for r in rows if r.dimensions == d], p)
            total += ss
        if best is None or total < best[0] - 1e-15:
            best = (total, p, coefs)
    assert best is not None, "no rows to fit"
    _, p, coefs = best
    model = CostModel(exponent=float(p), coefficients=coefs)
    ratios = [model.predict(r.dimensions, r.particles, r.steps, flowing=r.flowing,
                            effects=r.effects, amg=r.amg) / r.wall_s for r in rows]
    model.fit = {"rows": len(rows), "predicted_over_measured": {
        "min": float(min(ratios)), "median": float(np.median(ratios)),
        "max": float(max(ratios))}}
    return model


def load_model(path: Path = MODEL_PATH) -> CostModel:
    return CostModel.from_json(json.loads(path.read_text()))


def save_model(model: CostModel, path: Path = MODEL_PATH) -> Path:
    path.write_text(json.dumps(model.to_json(), indent=1) + "\n")
    return path


# ---- error bands -----------------------------------------------------------------------------
def error_band(band: dict, depth_cells: float) -> dict:
    """The case's error at a resolution, from its dx ladder: log-log interpolation between the
    two measured rungs around it (the band is their errors), extrapolated along the end segment
    outside the measured range (then `extrapolated` is true), but never to an error that grows
    with the resolution (a ladder that does not converge there gives its end rung's error).

    band: {"case", "metric", "resolution_label", "depth_per_resolution", "points": [[r, e]...]}
    """
    pts = sorted((float(r), float(e)) for r, e in band["points"]
                 if e is not None and math.isfinite(e) and e > 0)
    res = depth_cells / band["depth_per_resolution"]
    out = {"case": band["case"], "reference": band.get("reference"), "metric": band["metric"],
           "resolution_label": band["resolution_label"], "resolution": res}
    if not pts or res <= 0:
        return out | {"value": None, "low": None, "high": None, "extrapolated": True}
    if len(pts) == 1:
        e = pts[0][1]
        return out | {"value": e, "low": e, "high": e, "extrapolated": res != pts[0][0]}
    lr = np.log([p[0] for p in pts])
    le = np.log([p[1] for p in pts])
    x = math.log(res)
    k = int(np.clip(np.searchsorted(lr, x) - 1, 0, len(pts) - 2))
    slope = (le[k + 1] - le[k]) / (lr[k + 1] - lr[k])
    value = float(math.exp(le[k] + slope * (x - lr[k])))
    inside = lr[0] <= x <= lr[-1]
    if not inside and slope > 0:  # an error that grows with the resolution: not extrapolated
        value = pts[-1 if x > lr[-1] else 0][1]
    lo, hi = (sorted((pts[k][1], pts[k + 1][1])) if inside
              else sorted((value, pts[0 if x < lr[0] else -1][1])))
    return out | {"value": value, "low": float(lo), "high": float(hi),
                  "extrapolated": not inside}
