"""The accuracy cases: one small function pair per reference case, listed in CASES.

A case builds its scene for a rung's settings (`scene(**params)`) and measures the error of that
scene against its reference (`measure(scene, validation_dir)`), stepping the engine's own
Simulation (with the engine's watchdog where the flow can blow up), so the trajectory is the
one `engine.run` computes for the same scene with no frames. Wall time is not measured here:
engine.validation.ladder times `engine.run` separately.

Not here: Monai Valley (docs/engine.md: at the spacings this machine runs its gauges stand in
less than a particle of water).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.alpha import calibrate_alpha
from engine.errors import SimulationError
from engine.particles import FLUID, build_particles
from engine.scene import Scene
from engine.simulation import Simulation, State
from engine.validation import dam_break, solitary_beach, still_tank
from engine.watchdog import SPEED_FACTOR, Watchdog

# Physical size of the still tanks (m): the ladder refines dx in a fixed tank.
TANK_WIDTH = 0.1
TANK_DEPTH = 0.1
TANK_DURATION = 1.0
TANK_DT_MAX = 0.002
# Width (y) of the 3-D dam break, in column widths a: a slab with side walls.
DAM_3D_WIDTH = 0.5


@dataclass(frozen=True)
class Case:
    name: str
    dimensions: int
    reference: str
    metric: str  # the primary error measure (a key of measure()'s "errors")
    metric_label: str
    resolution_label: str  # what the resolution number of a rung means
    scene: Callable[..., Scene]
    measure: Callable[[Scene, Path], dict]
    resolution: Callable[[Scene], float]  # the resolution number of a scene of this case
    depth_cells: Callable[[float], float]  # water depth / dx at that resolution number


# ---- still tank ------------------------------------------------------------------------------
def still_tank_scene(dim: int, cells: int, *, alpha: float = 0.0, h_over_dx: float = 1.0,
                     rtol: float = 1e-6, viscosity: bool = False,
                     duration: float = TANK_DURATION) -> Scene:
    """A tank TANK_WIDTH wide, TANK_DEPTH deep, `cells` particles across the depth (3-D: the
    footprint is 0.8 of the depth, as in the tests' 8 x 8 x 10 tank)."""
    dx = TANK_DEPTH / cells
    across = cells if dim == 2 else max(2, round(0.8 * cells))
    sc = still_tank.scene(dim, cells=across, depth_cells=cells, dx=dx, duration=duration,
                          alpha=alpha, h_over_dx=h_over_dx, dt_max=min(TANK_DT_MAX, duration))
    data = sc.model_dump(mode="json")
    data["solver"]["rtol"] = rtol
    if viscosity:
        data["effects"]["viscosity"] = {"model": "laminar", "nu": 1e-6}
    return Scene.model_validate(data)


def _still_measure(scene: Scene, _validation_dir: Path) -> dict:
    m = still_tank.measure(scene)
    errors = {k: m[k] for k in ("bottom_pressure_error", "surface_displacement_dx",
                                "spurious_speed_ratio", "density_error_max",
                                "drift_last_half_dx")}
    ok = all(math.isfinite(v) for v in errors.values())
    return {"errors": errors, "steps": m["steps"], "wall_s": m["wall_s"],
            "completed": ok, "failure": None if ok else "non-finite values", "rollbacks": 0}


def _tank_cells(scene: Scene) -> float:
    return scene.fluid.boxes[0].size[-1] / scene.dx


# ---- dam break -------------------------------------------------------------------------------
def dam_break_scene(dim: int, width_over_dx: int, *, alpha: float | str = 0.0,
                    h_over_dx: float = 1.0, rtol: float = 1e-6,
                    duration: float | None = None,
                    wall_friction: dict | None = None) -> Scene:
    """Martin & Moyce's column (engine.validation.dam_break, wall_friction as there); in 3-D
    extruded DAM_3D_WIDTH a wide between side walls."""
    data = dam_break.scene(width_over_dx, alpha=alpha, h_over_dx=h_over_dx, rtol=rtol,
                           wall_friction=wall_friction).model_dump(mode="json")
    if duration is not None:
        data["duration"] = duration
    if dim == 3:
        a, w = dam_break.A, DAM_3D_WIDTH * dam_break.A
        data.update(dimensions=3, name=f"dam-break-mm-3d-{width_over_dx}",
                    domain={"min": [0, 0, 0], "max": [6 * a, w, 3 * a]},
                    fluid={"boxes": [{"min": [0, 0, 0], "max": [a, w, 2 * a]}]})
    return Scene.model_validate(data)


def _speed_limit(scene: Scene, state: State) -> float:
    """engine.runner's watchdog limit for a scene without forcing effects: SPEED_FACTOR
    times the free-fall speed of the water column, plus 1 m/s."""
    fluid = state.position[state.kind == FLUID]
    height = float(np.ptp(fluid[:, -1])) + scene.dx
    g = math.sqrt(sum(c * c for c in scene.gravity_vector))
    return SPEED_FACTOR * math.sqrt(2.0 * g * height) + 1.0


def track(scene: Scene, sample: Callable[[Simulation], float | tuple[float, ...]]) -> dict:
    """Step the scene with the engine's watchdog (as engine.run does, frames off); `sample`
    after every standing step. Returns times, samples, steps, rollbacks and the failure."""
    particles = build_particles(scene)
    state = State.at_rest(particles)
    alpha = calibrate_alpha(scene).alpha if scene.alpha == "auto" else float(scene.alpha)
    sim = Simulation(scene, state, alpha=alpha, particles=particles)
    watchdog = Watchdog(speed_limit=_speed_limit(scene, state))  # as engine.runner sets it
    watchdog.snapshot(sim)
    times: list[float] = []
    values: list[float] = []
    failure = None
    try:
        while sim.state.time < scene.duration - 1e-9:
            record = sim.step(dt_cap=scene.duration - sim.state.time)
            if not watchdog.after_step(sim, record.values):
                keep = int(np.searchsorted(times, sim.state.time + 1e-12))
                del times[keep:], values[keep:]
                continue
            times.append(sim.state.time)
            values.append(sample(sim))
            if sim.state.step % watchdog.every == 0:
                watchdog.snapshot(sim)
    except SimulationError as exc:
        failure = str(exc)
    return {"times": np.array(times), "values": np.array(values), "steps": sim.state.step,
            "rollbacks": len(watchdog.events), "failure": failure}


def _timed(scene: Scene, sample: Callable[[Simulation], float | tuple[float, ...]]) -> dict:
    """track() of the scene with its wall time as "wall_s"."""
    import time

    tic = time.perf_counter()
    run = track(scene, sample)
    run["wall_s"] = time.perf_counter() - tic
    return run


def _outcome(run: dict) -> dict:
    """The fields of a measure that describe how its run went."""
    return {"steps": run["steps"], "wall_s": run["wall_s"], "rollbacks": run["rollbacks"],
            "completed": run["failure"] is None, "failure": run["failure"]}


def surge_front(sim: Simulation) -> float:
    fluid = sim.state.kind == FLUID
    return dam_break.front(sim.state.position[fluid], sim.scene.dx)


def front_and_height(sim: Simulation) -> tuple[float, float]:
    """The surge front and the residual height at the back wall (engine.validation.dam_break)."""
    fluid = sim.state.position[sim.state.kind == FLUID]
    return (dam_break.front(fluid, sim.scene.dx),
            dam_break.residual_height(fluid, sim.scene.dx))


def _dam_measure(scene: Scene, validation_dir: Path) -> dict:
    ref = dam_break.reference(validation_dir)
    href = dam_break.height_reference(validation_dir)
    run = _timed(scene, front_and_height)
    samples = run["values"].reshape(-1, 2)
    # RMS over the reference points reached (all of them unless the run failed early).
    t_end = dam_break.laboratory_clock(run["times"][-1]) if run["times"].size else 0.0
    reached = ref[ref[:, 0] <= t_end]
    h_reached = href[href[:, 0] * math.sqrt(2) <= t_end]
    errors = {"front_rms": (dam_break.rms_error(run["times"], samples[:, 0], reached)
                            if reached.size else math.nan),
              "reference_points": int(reached.shape[0])}
    if h_reached.size:  # a short run may end before the first height point
        errors["height_rms"] = dam_break.height_rms_error(run["times"], samples[:, 1],
                                                          h_reached)
    return {"errors": errors, **_outcome(run)}


def _width_cells(scene: Scene) -> float:
    return dam_break.A / scene.dx


# ---- solitary wave on a beach ---------------------------------------------------------------
def _beach_measure(scene: Scene, validation_dir: Path) -> dict:
    run = _timed(scene, surge_front)
    runup = solitary_beach.runup(run["values"]) / solitary_beach.DEPTH
    lab = solitary_beach.laboratory(validation_dir)
    return {"errors": {"runup_error": abs(runup - lab) / lab, "runup_over_d": runup,
                       "laboratory_over_d": lab}, **_outcome(run)}


def _depth_cells(scene: Scene) -> float:
    return solitary_beach.DEPTH / scene.dx


CASES: dict[str, Case] = {
    "still_tank_2d": Case(
        "still_tank_2d", 2, "hydrostatics: p = rho0 g H at the floor, u = 0",
        "bottom_pressure_error", "bottom-pressure error / (rho0 g H)", "depth / dx",
        lambda cells, **kw: still_tank_scene(2, cells, **kw), _still_measure, _tank_cells,
        lambda r: r),
    "still_tank_3d": Case(
        "still_tank_3d", 3, "hydrostatics: p = rho0 g H at the floor, u = 0",
        "bottom_pressure_error", "bottom-pressure error / (rho0 g H)", "depth / dx",
        lambda cells, **kw: still_tank_scene(3, cells, **kw), _still_measure, _tank_cells,
        lambda r: r),
    "dam_break_2d": Case(
        "dam_break_2d", 2, "Martin & Moyce 1952, n^2 = 2, surge front Z(T), T <= 3",
        "front_rms", "surge-front RMS of Z = x/a", "a / dx",
        lambda cells, **kw: dam_break_scene(2, cells, **kw), _dam_measure, _width_cells,
        lambda r: 2 * r),
    "dam_break_3d": Case(
        "dam_break_3d", 3, "Martin & Moyce 1952, n^2 = 2, surge front Z(T), T <= 3 "
        f"(column extruded {DAM_3D_WIDTH} a between side walls)",
        "front_rms", "surge-front RMS of Z = x/a", "a / dx",
        lambda cells, **kw: dam_break_scene(3, cells, **kw), _dam_measure, _width_cells,
        lambda r: 2 * r),
    "solitary_beach_2d": Case(
        "solitary_beach_2d", 2, f"Synolakis 1987, a solitary wave H/d = "
        f"{solitary_beach.H_OVER_D} (breaking) up a 1:{solitary_beach.COT_BETA} beach: the "
        "laboratory's maximum run-up", "runup_error", "run-up error |R - R_lab| / R_lab",
        "depth / dx", lambda cells, **kw: solitary_beach.scene(cells, **kw), _beach_measure,
        _depth_cells, lambda r: r),
}
