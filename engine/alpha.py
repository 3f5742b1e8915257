"""alpha = "auto": the seed's hydrostatic pre-analysis.

A small still tank at the scene's dx, time step and h/dx is run for each candidate alpha; the
one with the least pressure error against hydrostatics plus density drift wins. The lattice is
jittered (0.05 dx, fixed seed) so that it is not already in exact equilibrium, as a particle
model of real terrain never is. Results are cached per calibration tank (its scene JSON: dx,
dt, h/dx, rho0, free-surface and solver settings) and per engine source: a choice made by an
earlier engine is not reused, since a change to the step can move the best alpha.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.particles import FLUID, build_particles
from engine.scene import Scene
from engine.simulation import Simulation, State
from engine.timestep import nominal_dt

CANDIDATES = (0.0, 0.01, 0.05, 0.1, 0.2, 0.5, 1.0)
TANK_CELLS = {2: (16, 16), 3: (8, 8, 10)}  # fluid particles per axis (last = depth)
STEPS = 100
JITTER = 0.05


@dataclass(frozen=True)
class AlphaChoice:
    alpha: float
    scores: dict[str, float]  # candidate -> pressure error + density drift
    cached: bool


def _cache_path() -> Path:
    base = os.environ.get("RUNUP_CACHE_DIR", str(Path.home() / ".cache" / "runup"))
    return Path(base) / "alpha.json"


@functools.cache
def engine_digest() -> str:
    """A hash of the engine's Python source (every module under engine/)."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_key(tank: Scene) -> str:
    scene = hashlib.sha256(tank.model_dump_json().encode()).hexdigest()[:16]
    return f"{tank.dimensions}d:dx={tank.dx:.6g}:{scene}:{engine_digest()}"


def tank_scene(scene: Scene, dt: float) -> Scene:
    cells = TANK_CELLS[scene.dimensions]
    size = [c * scene.dx for c in cells]
    top = size[:-1] + [1.5 * size[-1]]
    data = {
        "version": 1,
        "name": "alpha-calibration",
        "dimensions": scene.dimensions,
        "domain": {"min": [0.0] * scene.dimensions, "max": top},
        "fluid": {"boxes": [{"min": [0.0] * scene.dimensions, "max": size}]},
        "dx": scene.dx,
        "h_over_dx": scene.h_over_dx,
        "duration": STEPS * dt,
        "time_step": {"dt": dt},
        "alpha": 0.0,
        "rho0": scene.rho0,
        "free_surface": scene.free_surface.model_dump(),
        "solver": scene.solver.model_dump(),
    }
    return Scene.model_validate(data)


def score_alpha(tank: Scene, alpha: float) -> float:
    particles = build_particles(tank)
    rng = np.random.default_rng(0)
    fluid = particles.kind == FLUID
    shape = (int(fluid.sum()), tank.dimensions)
    particles.position[fluid] += rng.uniform(-JITTER, JITTER, shape) * tank.dx
    sim = Simulation(tank, State.at_rest(particles), alpha=alpha)
    drift = 0.0
    for _ in range(STEPS):
        record = sim.step()
        speed = record.values["max_speed"]
        if not math.isfinite(speed) or speed > 10.0 * math.sqrt(9.81 * tank.domain.max[-1]):
            return math.inf
        drift = max(drift, record.values["density_error_mean"])
    st = sim.state
    f = st.kind == FLUID
    depth = tank.fluid.boxes[0].max[-1]
    g = abs(tank.gravity_vector[-1])
    hydro = tank.rho0 * g * (depth - st.position[f, -1])
    p_err = float(np.mean(np.abs(st.pressure[f] - hydro))) / (tank.rho0 * g * depth)
    return p_err + drift


def calibrate_alpha(scene: Scene) -> AlphaChoice:
    tank = tank_scene(scene, nominal_dt(scene))
    key = cache_key(tank)
    path = _cache_path()
    cache = json.loads(path.read_text()) if path.exists() else {}
    if key in cache:
        entry = cache[key]
        return AlphaChoice(entry["alpha"], entry["scores"], cached=True)
    raw = {str(a): score_alpha(tank, a) for a in CANDIDATES}
    best = min(CANDIDATES, key=lambda a: raw[str(a)])
    # A candidate that blew up has no score (None in JSON, which has no infinity).
    scores = {k: (v if math.isfinite(v) else None) for k, v in raw.items()}
    # Choices of earlier engines can never be hit again: drop them.
    cache = {k: v for k, v in cache.items() if k.endswith(engine_digest())}
    cache[key] = {"alpha": best, "scores": scores}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(cache, indent=1))
    os.replace(tmp, path)
    return AlphaChoice(best, scores, cached=False)
