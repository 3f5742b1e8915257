"""report.json: what ran, what it cost, how accurate it was."""

from __future__ import annotations

import numpy as np

from engine import __version__
from engine.particles import FLUID, ParticleSet
from engine.scene import Scene


def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    a = np.asarray(values, dtype=float)
    return {"min": float(a.min()), "median": float(np.median(a)), "max": float(a.max())}


def build_report(
    scene: Scene,
    particles: ParticleSet,
    meta: dict,
    diagnostics: dict[str, list[float]],
    phases: dict[str, float],
    wall: float,
    events: list[dict],
    outputs: dict,
    effects: dict[str, dict],
) -> dict:
    """effects: each enabled effect's summary; its wall time is the phase of its name."""
    steps = len(diagnostics["dt"])
    stepping = sum(phases.values())
    effects = {
        name: {"wall_s": phases.get(name, 0.0),
               "share": phases.get(name, 0.0) / stepping if stepping else 0.0, **summary}
        for name, summary in effects.items()
    }
    n_fluid = int(np.count_nonzero(particles.kind == FLUID))
    return {
        "engine_version": __version__,
        "scene": scene.model_dump(mode="json"),
        "particles": {"fluid": n_fluid, "wall": int(particles.kind.size - n_fluid),
                      "total": int(particles.kind.size)},
        "alpha": meta["alpha"],
        "steps": steps,
        "simulated_s": diagnostics["time"][-1] if steps else 0.0,
        "wall_s": wall,
        "compile_s": meta["compile_s"],
        "phases_s": phases,
        "effects": effects,
        "dt": _stats(diagnostics["dt"]),
        "cfl_violations": meta["cfl_violations"],
        "ppe": {"iterations": _stats(diagnostics["ppe_iterations"]),
                "residual_max": max(diagnostics["ppe_residual"], default=0.0),
                "setups": int(sum(diagnostics.get("ppe_setups", ()))),
                "rtol": scene.solver.rtol},
        "density_error_max": max(diagnostics["density_error_max"], default=0.0),
        "max_speed": max(diagnostics["max_speed"], default=0.0),
        "fluid_particle_steps_per_s": n_fluid * steps / stepping if stepping else None,
        "watchdog": {"rollbacks": len(events), "events": events},
        "outputs": outputs,
    }
