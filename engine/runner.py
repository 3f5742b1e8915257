"""engine.run: scene in, result files out.

Builds the particle model (or resumes from a checkpoint), resolves alpha, steps to the end with
the stability watchdog, stages frames, and writes result.h5, report.json and the derived
products (XDMF, images, inundation maps) into out_dir.
"""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

import numpy as np

from engine import __version__
from engine.allocator import keep_freed_memory
from engine.alpha import calibrate_alpha
from engine.checkpoint import FrameStore, load_checkpoint, save_checkpoint
from engine.errors import Cancelled
from engine.output.hdf5 import write_result
from engine.particles import FLUID, build_particles
from engine.progress import Progress, Result
from engine.report import build_report
from engine.scene import Scene, load_scene
from engine.simulation import Simulation, State
from engine.watchdog import SPEED_FACTOR, Watchdog

EPS_T = 1e-9


def _as_scene(scene: Scene | dict | str) -> Scene:
    return scene if isinstance(scene, Scene) else load_scene(scene)


def _speed_limit(sim: Simulation) -> float:
    state, scene = sim.state, sim.scene
    fluid = state.position[state.kind == FLUID]
    height = float(np.ptp(fluid[:, -1])) + scene.dx if len(fluid) else scene.dx
    g = math.sqrt(sum(c * c for c in scene.gravity_vector))
    forcing = sum(e.forcing_speed for e in sim.effects)
    return SPEED_FACTOR * (math.sqrt(2.0 * g * height) + forcing) + 1.0


def _inundation(scene: Scene, terrain):  # noqa: ANN001, ANN202 - optional output product
    from engine.output.inundation import InundationGrid

    height = terrain.height_at if terrain is not None else None
    return InundationGrid.from_scene(scene, height)


def run(
    scene: Scene | dict | str,
    out_dir: str | Path | None = None,
    *,
    progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    checkpoint_path: str | Path | None = None,
    checkpoint_every: int = 100,
    max_particles: int | None = None,
) -> Result:
    """Run a scene to its duration and write its results into out_dir (a new temporary
    directory if None). With checkpoint_path, a checkpoint is written every checkpoint_every
    steps, and an existing one is resumed from (the result equals an uninterrupted run's).
    Raises SceneError for a scene that cannot be built, SimulationError when the watchdog gives
    up, Cancelled when should_stop() turns true."""
    scene = _as_scene(scene)
    keep_freed_memory()
    out = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="runup-"))
    out.mkdir(parents=True, exist_ok=True)
    ckpt = Path(checkpoint_path) if checkpoint_path is not None else None
    stage = FrameStore((ckpt.parent / (ckpt.name + ".frames")) if ckpt else out / ".frames")
    wall0 = time.perf_counter()

    particles = build_particles(scene, max_particles)
    if ckpt is not None and ckpt.exists():
        state, meta = load_checkpoint(ckpt)
    else:
        state = State.at_rest(particles)
        meta = {"frames_done": 0, "diagnostics": {},
                "phases": {}, "cfl_violations": 0, "dt_scale": 1.0, "events": [],
                "wall_before": 0.0, "compile_s": None}
        if scene.alpha == "auto":
            choice = calibrate_alpha(scene)
            meta["alpha"] = {"value": choice.alpha, "mode": "auto", "scores": choice.scores,
                             "cached": choice.cached}
        else:
            meta["alpha"] = {"value": float(scene.alpha), "mode": "given"}
    sim = Simulation(scene, state, alpha=meta["alpha"]["value"], particles=particles)
    sim.dt_scale = meta["dt_scale"]
    watchdog = Watchdog(speed_limit=_speed_limit(sim), events=meta["events"])
    diagnostics = meta["diagnostics"]
    for k in sim.diagnostic_names:
        diagnostics.setdefault(k, [])
    grid_path = ckpt.parent / (ckpt.name + ".inundation.h5") if ckpt else None
    if grid_path is not None and grid_path.exists() and state.step > 0:
        from engine.output.inundation import InundationGrid

        grid = InundationGrid.read(grid_path)
    else:
        grid = _inundation(scene, particles.terrain)
        fluid0 = state.kind == FLUID
        grid.update(state.time, state.position[fluid0], state.velocity[fluid0], scene.dx)
    phases = defaultdict(float, meta["phases"])
    frame_times = sorted(set(scene.outputs.frames))
    frames_done = meta["frames_done"]

    def stage_frame(t: float) -> None:
        nonlocal frames_done
        arrays = sim.active_arrays()
        arrays["kind"] = arrays["kind"].astype(np.int8)
        stage.put(frames_done, t, arrays)
        frames_done += 1

    while frames_done < len(frame_times) and frame_times[frames_done] <= state.time + EPS_T:
        stage_frame(sim.state.time)

    def snapshot(barrier: bool = False) -> None:
        """The watchdog's snapshot of the state, and of what the run has recorded by then, so
        that a rollback also takes back the discarded steps' diagnostics, frames and maxima."""
        watchdog.snapshot(sim, extra=dict(
            diag_len=len(diagnostics["time"]), frames_done=frames_done,
            cfl_violations=meta["cfl_violations"], grid=copy.deepcopy(grid)), barrier=barrier)

    def roll_back() -> None:
        nonlocal frames_done, grid
        bookmark = watchdog.restored
        for values in diagnostics.values():
            del values[bookmark["diag_len"]:]
        frames_done = bookmark["frames_done"]  # later frames are staged again, overwritten
        meta["cfl_violations"] = bookmark["cfl_violations"]
        grid = copy.deepcopy(bookmark["grid"])

    snapshot()
    step_wall0 = time.perf_counter()
    t_start = sim.state.time
    steps_this_attempt = 0
    while sim.state.time < scene.duration - EPS_T:
        if should_stop is not None and should_stop():
            raise Cancelled("stopped on request")
        t = sim.state.time
        cap = scene.duration - t
        if frames_done < len(frame_times):
            cap = min(cap, frame_times[frames_done] - t)
        tic = time.perf_counter()
        record = sim.step(dt_cap=cap)
        if meta["compile_s"] is None:  # the first step compiles the kernels
            meta["compile_s"] = time.perf_counter() - tic
        if not watchdog.after_step(sim, record.values):
            roll_back()
            continue
        steps_this_attempt += 1
        for k in diagnostics:
            diagnostics[k].append(float(record.values[k]))
        for k, v in record.phases.items():
            phases[k] += v
        meta["cfl_violations"] += int(record.cfl_violated)
        tic = time.perf_counter()
        fluid = sim.state.kind[: sim.n_active] == FLUID
        grid.update(sim.state.time, sim.state.position[: sim.n_active][fluid],
                    sim.state.velocity[: sim.n_active][fluid], scene.dx)
        while (frames_done < len(frame_times)
               and frame_times[frames_done] <= sim.state.time + EPS_T):
            stage_frame(sim.state.time)
        phases["output"] += time.perf_counter() - tic
        step = sim.state.step
        at_checkpoint = ckpt is not None and step % checkpoint_every == 0
        if step % watchdog.every == 0 and not at_checkpoint:
            snapshot()
        if at_checkpoint:
            # The resumed run starts from a re-ordered state and a new AMG hierarchy: do the
            # same here, so that both take the same steps.
            sim.rebuild()
            sim.solver.invalidate()
            meta.update(frames_done=frames_done, phases=dict(phases), dt_scale=sim.dt_scale,
                        time=sim.state.time, step=step,
                        wall_before=meta["wall_before"] + time.perf_counter() - wall0)
            tmp_grid = grid_path.with_name(grid_path.name + f".tmp{os.getpid()}")
            grid.write(tmp_grid)
            os.replace(tmp_grid, grid_path)  # before the checkpoint that refers to it
            save_checkpoint(ckpt, sim.state, meta)
            snapshot(barrier=True)  # a rollback never goes back past the checkpoint on disk
            wall0 = time.perf_counter()
        if progress is not None:
            elapsed = time.perf_counter() - step_wall0
            done = sim.state.time - t_start
            eta = elapsed * (scene.duration - sim.state.time) / done if done > 0 else None
            progress(Progress(sim.state.time, scene.duration, step, elapsed, eta))

    wall = meta["wall_before"] + time.perf_counter() - wall0
    files = {"result.h5": write_result(
        out / "result.h5", scene_json=scene.model_dump_json(), engine_version=__version__,
        dimensions=scene.dimensions, dx=scene.dx, frames=stage.frames(frames_done),
        diagnostics=diagnostics, effects={e.name: e.results(sim) for e in sim.effects})}
    from engine.output.products import finish_outputs

    products = finish_outputs(files["result.h5"], out, scene=scene, inundation=grid)
    files.update(products["files"])
    report = build_report(scene, particles, meta, diagnostics, dict(phases), wall,
                          watchdog.events, products["report"],
                          {e.name: e.summary(sim) for e in sim.effects})
    report_path = out / "report.json"
    tmp = report_path.with_name(f"report.json.tmp{os.getpid()}")
    tmp.write_text(json.dumps(report, indent=1))
    os.replace(tmp, report_path)
    files["report.json"] = report_path
    if ckpt is None:  # with a checkpoint, the caller owns the staging (a retry may need it)
        shutil.rmtree(stage.directory, ignore_errors=True)
    return Result(out_dir=out, report=report, files=files)
