"""Cost estimates for a scene: particles, memory, steps, predicted wall time, expected error.

- Particles: the engine's own count (`engine.particles.estimate_particle_count`); the
  particles in a step (fluid plus the walls within reach of fluid, engine.active) from the
  geometry: walls inside the fluid's box dilated by the engine's active reach (the support
  plus ACTIVE_MARGIN spacings, engine.simulation), the box growing with the
  flow (the distance covered at the flow speed below; the water thinning as it spreads) for
  moving water, averaged over the run;
  for terrain scenes up to EXACT_TERRAIN_PARTICLES particles, the engine's own simulation is
  set up and counted (the total, and the particles its first step takes); above that,
  every wall times the share of terrain columns within that reach of water (from a
  160-column sample of the height field), which counted Monai's walls under the tank floor
  and twice its active set (66,698 against 34,550 at dx 0.05 m; 306,335 against 170,304 at
  0.025 m).
- Steps: the engine's dt = min(C_cfl h / u, C_f sqrt(h / g), C_visc h^2 / nu, max) integrated
  over the run with u(t) = min(c g t, u_max), u_max = k sqrt(2 g H_drop): H_drop is how far the
  water's top is above its level at rest; k is the ladder's median max speed over
  sqrt(2 g H_drop) (`flow_speed_factor` in the cost model), c is fitted to its step counts
  (`flow_ramp`). Water at rest (H_drop < dx) runs at the force bound. The active region's
  spread is the distance the same u(t) covers.
- Wall time: the fitted cost law (service.cost_model, service/cost_model.json), with the PPE
  solver the engine will pick for that many particles.
- Error band: the accuracy ladder's error at the scene's resolution (water depth / dx) for the
  measured case closest to the scene (dam break for moving water, still tank for water at
  rest; the scene's dimension when measured), log-log interpolated.
Memory is a rough per-particle figure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from engine.errors import SceneError, TerrainError
from engine.particles import union_counts
from engine.scene import Box, Scene
from service.cost_model import MODEL_PATH, CostModel, error_band, load_model

# Bytes per particle: fields, neighbour lists and the pressure matrix row (3-D has ~4x the
# neighbours of 2-D).
BYTES_PER_PARTICLE = {2: 1_000, 3: 4_000}
TIME_SAMPLES = 9  # over the run, for the mean active count of a moving scene
# Terrain scenes up to this many particles (by the engine's count) are set up and counted
# exactly: 0.9 s for Monai's 261k at dx 0.025 m.
EXACT_TERRAIN_PARTICLES = 1_000_000


@dataclass(frozen=True)
class Estimate:
    particles: int
    memory_bytes: int
    steps: int
    wall_seconds: float
    active_particles: int = 0  # fluid + walls in a step, mean over the run
    flowing: bool = False
    flow_speed: float = 0.0  # u_max of the step estimate (m/s)
    error_band: dict | None = None
    unmeasured_effects: list[str] = field(default_factory=list)
    cost_model: str = ""


@lru_cache(maxsize=1)
def _model() -> CostModel:
    return load_model(MODEL_PATH)


def particle_count(scene: Scene) -> int:
    """Raises SceneError when the count cannot be computed (e.g. absurd dx)."""
    from engine.particles import estimate_particle_count

    try:
        return int(estimate_particle_count(scene))
    except (OverflowError, MemoryError, ValueError) as exc:
        if isinstance(exc, SceneError | TerrainError):
            raise
        raise SceneError("dx", "the particle count is too large to compute; increase dx") from None


# ---- the water: height, level at rest, speed -------------------------------------------------
def _g(scene: Scene) -> float:
    return math.sqrt(sum(c * c for c in scene.gravity_vector)) or 9.81


def water_drop(scene: Scene) -> float:
    """How far the water's top lies above the level it comes to rest at (m); 0 for terrain
    scenes at their still-water level."""
    if not scene.fluid.boxes:
        return 0.0
    d = scene.dimensions
    footprint = math.prod(scene.domain.size[: d - 1])
    volume = sum(math.prod(b.size) for b in scene.fluid.boxes)
    rest = scene.domain.min[-1] + volume / footprint
    return max(0.0, max(b.max[-1] for b in scene.fluid.boxes) - rest)


def water_depth(scene: Scene) -> float:
    """The deepest water column at the start (m)."""
    depths = [b.size[-1] for b in scene.fluid.boxes]
    if scene.terrain is not None and scene.still_water_level is not None:
        depths.append(scene.still_water_level - scene.domain.min[-1])
    return max(depths, default=scene.domain.size[-1])


def flow_speed(scene: Scene, model: CostModel) -> float:
    """u_max: k sqrt(2 g H_drop) for falling water; for an inflow its stream speed plus
    sqrt(g height) when given, else the largest water speed of its record (a wave's particle
    velocity, not its celerity: Monai's record moves water at 0.13 m/s, and its runs step at
    the force bound, 2,063 steps at dx 0.025 m where the celerity predicted 4,848); 0 at rest."""
    speed = 0.0
    drop = water_drop(scene)
    if drop > scene.dx:
        speed = model.fit.get("flow_speed_factor", 1.0) * math.sqrt(2 * _g(scene) * drop)
    inflow = scene.effects.inflow
    if inflow is not None:
        if inflow.velocity is not None:
            speed = max(speed, abs(inflow.velocity)
                        + math.sqrt(_g(scene) * max(inflow.height or 0.0, 0.0)))
        else:
            from engine.effects.inflow import peak_velocity

            speed = max(speed, peak_velocity(scene, max(water_depth(scene), scene.dx)))
    return speed


def speed_profile(scene: Scene, u_max: float, ramp: float,
                  samples: int = 2001) -> tuple[np.ndarray, np.ndarray]:
    """(t, u): the flow speed over the run, u = min(ramp g t, u_max)."""
    t = np.linspace(0.0, scene.duration, samples)
    return t, np.minimum(ramp * _g(scene) * t, u_max)


def expected_steps(scene: Scene, u_max: float, ramp: float = 1.0,
                   samples: int = 2001) -> float:
    """Steps of the engine's time-step policy (engine.timestep) over the run."""
    ts = scene.time_step
    if ts.dt is not None:
        return scene.duration / ts.dt
    g, h = _g(scene), scene.h
    dt_rest = ts.force * math.sqrt(h / g)
    if scene.nu > 0:
        dt_rest = min(dt_rest, ts.viscous * h * h / scene.nu)
    if ts.max is not None:
        dt_rest = min(dt_rest, ts.max)
    if u_max <= 0:
        return scene.duration / dt_rest
    cfl = ts.cfl if ts.cfl is not None else 0.25
    t, u = speed_profile(scene, u_max, ramp, samples)
    rate = np.maximum(1.0 / dt_rest, u / (cfl * h))  # steps per simulated second
    return float(np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t)))


# ---- the particles in a step -----------------------------------------------------------------
def _lattice_in(lo: float, hi: float, a: float, b: float, dx: float) -> int:
    """Lattice sites a + (i + 1/2) dx < b that lie in [lo, hi]."""
    lo, hi = max(lo, a), min(hi, b)
    return max(0, math.floor((hi - a) / dx - 0.5 + 1e-9) - math.ceil((lo - a) / dx - 0.5 - 1e-9)
               + 1) if hi > lo else 0


def _walls_in(scene: Scene, region: Box) -> float:
    """Wall particles of the domain's shell and the obstacles that lie inside `region`."""
    dx, layers, d = scene.dx, scene.wall_layers, scene.dimensions
    outer = [_lattice_in(lo, hi, a - layers * dx, b + layers * dx, dx)
             for lo, hi, a, b in zip(region.min, region.max, scene.domain.min, scene.domain.max,
                                     strict=True)]
    inner = [_lattice_in(lo, hi, a, b, dx)
             for lo, hi, a, b in zip(region.min, region.max, scene.domain.min, scene.domain.max,
                                     strict=True)]
    closed = 1.0 - len(scene.domain.open_sides) / (2 * d)
    walls = closed * (math.prod(outer) - math.prod(inner))
    # The obstacles' union inside the region (a staircase of overlapping steps counts once).
    clipped = [Box(min=np.maximum(ob.min, region.min).tolist(),
                   max=np.minimum(ob.max, region.max).tolist())
               for ob in scene.obstacles.boxes
               if np.all(np.minimum(ob.max, region.max) > np.maximum(ob.min, region.min))]
    return walls + union_counts([], clipped, np.asarray(scene.domain.min), dx)[1]


def _fluid_box(scene: Scene) -> Box:
    lo = np.min([b.min for b in scene.fluid.boxes], axis=0)
    hi = np.max([b.max for b in scene.fluid.boxes], axis=0)
    return Box(min=lo.tolist(), max=hi.tolist())


def active_particles(scene: Scene, n_total: float, u_max: float, ramp: float = 1.0) -> float:
    """Mean particles in a step over the run (see the module docstring). Terrain scenes: the
    fluid plus every wall (terrain and domain shell) times the share of the terrain's columns
    within reach of water."""
    n_fluid = float(sum(math.prod(max(1, round(s / scene.dx)) for s in b.size)
                        for b in scene.fluid.boxes))
    if scene.terrain is not None:
        from engine.terrain.model import estimate_terrain_particles

        n_fluid += estimate_terrain_particles(scene)[0]
        return n_fluid + max(0.0, n_total - n_fluid) * _wet_fraction(scene)
    reach = active_reach(scene)
    box = _fluid_box(scene)
    t, u = speed_profile(scene, u_max, ramp)
    front = np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t))])
    lo, hi = np.asarray(box.min), np.asarray(box.max)
    dom_lo, dom_hi = np.asarray(scene.domain.min), np.asarray(scene.domain.max)
    area0 = float(np.prod(hi[:-1] - lo[:-1]))
    counts = []
    for dist in np.interp(np.linspace(0.0, scene.duration, TIME_SAMPLES), t, front):
        # The water spreads by dist on every horizontal side and thins as it does (its
        # volume kept), down to its depth at rest.
        a = np.maximum(lo[:-1] - dist, dom_lo[:-1])
        b = np.minimum(hi[:-1] + dist, dom_hi[:-1])
        depth = max(hi[-1] - lo[-1] - water_drop(scene), (hi[-1] - lo[-1]) * area0
                    / float(np.prod(b - a)))
        region = Box(min=[*(a - reach), lo[-1] - reach],
                     max=[*(b + reach), lo[-1] + depth + reach])
        counts.append(_walls_in(scene, region))
    return n_fluid + float(np.mean(counts))


def active_reach(scene: Scene) -> float:
    """How far from fluid a wall takes part in a step (engine.active, engine.simulation)."""
    from engine.simulation import ACTIVE_MARGIN

    return scene.support + ACTIVE_MARGIN * scene.dx


def _wet_fraction(scene: Scene, samples: int = 160) -> float:
    """Share of the terrain's columns within reach of water (ground below the still-water
    level, dilated by the active reach), from a coarse sample of the height field."""
    from scipy.ndimage import binary_dilation

    from engine.terrain.heightfield import HeightField
    from engine.terrain.model import resolve_path
    from engine.terrain.stl import read_stl

    lo, hi = scene.domain.min, scene.domain.max
    xs = np.linspace(lo[0], hi[0], samples)
    ys = np.linspace(lo[1], hi[1], max(2, round(samples * (hi[1] - lo[1]) / (hi[0] - lo[0]))))
    try:
        hf = HeightField.from_mesh(read_stl(resolve_path(scene.terrain.stl)), xs, ys)
    except (OSError, ValueError, TerrainError):
        return 1.0
    z = np.where(np.isfinite(hf.z), hf.z, -np.inf)
    wet = z < scene.still_water_level
    cells = max(1, math.ceil(active_reach(scene) / (xs[1] - xs[0])))
    return float(binary_dilation(wet, iterations=cells).mean())


def uses_amg(scene: Scene, active: float) -> bool:
    """Whether the PPE is solved with AMG (engine.ppe.solve: "auto" switches by rows)."""
    from engine.ppe.solve import AUTO_AMG_THRESHOLD

    method = scene.solver.method
    return method == "amg" or (method == "auto" and active >= AUTO_AMG_THRESHOLD)


def _error_case(scene: Scene, flowing: bool, bands: dict) -> str | None:
    kind = "dam_break" if flowing else "still_tank"
    for name in (f"{kind}_{scene.dimensions}d", f"{kind}_2d", f"{kind}_3d"):
        if name in bands:
            return name
    return None


def terrain_counts(scene: Scene) -> tuple[int, int]:
    """(all particles, particles in the first step) of a terrain scene: the engine's own
    simulation set up at t = 0 (its effects attached, an inflow's buffer included), no step
    taken."""
    from engine.particles import build_particles
    from engine.simulation import Simulation, State

    particles = build_particles(scene, EXACT_TERRAIN_PARTICLES)
    sim = Simulation(scene, State.at_rest(particles), alpha=0.0, particles=particles)
    return len(sim.state.kind), sim.n_active


def estimate(scene: Scene, model: CostModel | None = None) -> Estimate:
    model = model or _model()
    n = particle_count(scene)
    d = scene.dimensions
    u_max = flow_speed(scene, model)
    ramp = model.fit.get("flow_ramp", 1.0)
    steps_f = min(expected_steps(scene, u_max, ramp), 1e15)
    if scene.terrain is not None and n <= EXACT_TERRAIN_PARTICLES:
        n, first = terrain_counts(scene)
        active = float(first)
    else:
        active = min(float(n), active_particles(scene, float(n), u_max, ramp))
    effects = sorted(k for k, v in scene.effects if v is not None)
    wall = model.predict(d, active, steps_f, flowing=u_max > 0, effects=effects,
                         amg=uses_amg(scene, active), alpha_auto=scene.alpha == "auto")
    case = _error_case(scene, u_max > 0, model.error_bands)
    band = (error_band(model.error_bands[case], water_depth(scene) / scene.dx)
            if case is not None else None)
    return Estimate(
        particles=n,
        memory_bytes=int(min(n * BYTES_PER_PARTICLE[d], 2**62)),
        steps=int(math.ceil(steps_f)),
        wall_seconds=float(min(wall, 1e18)),
        active_particles=int(active),
        flowing=u_max > 0,
        flow_speed=float(u_max),
        error_band=band,
        unmeasured_effects=model.unmeasured_effects(d, effects),
        cost_model=f"fitted on engine {model.fit.get('engine_commit', '?')}, "
                   f"{model.fit.get('rows', 0)} runs",
    )
