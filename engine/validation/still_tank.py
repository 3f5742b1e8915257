"""Still-water tank: water at rest must stay at rest with hydrostatic pressure.

Measures, over a run of `duration` seconds (the issue's acceptance figures):
- bottom pressure: the lowest fluid layer's mean pressure extrapolated to the floor, against
  rho0 g H;
- surface: the largest vertical displacement of a particle of the starting top layer, in dx;
- spurious speed: the largest particle speed over the run, against sqrt(g H);
- density error: the largest |rho - rho_lattice| / rho_lattice of particles with a full support;
- drift: the top layer's mean height change over the last half of the run, in dx.
"""

from __future__ import annotations

import math
import time

import numpy as np

from engine.particles import FLUID, build_particles
from engine.scene import Scene
from engine.simulation import Simulation, State


def scene(dim: int, *, cells: int = 20, depth_cells: int = 20, dx: float = 0.005,
          duration: float = 5.0, alpha: float = 0.0, h_over_dx: float = 1.0,
          dt_max: float = 0.005) -> Scene:
    width = [cells * dx] * (dim - 1)
    depth = depth_cells * dx
    return Scene.model_validate({
        "version": 1, "name": f"still-tank-{dim}d", "dimensions": dim,
        "domain": {"min": [0.0] * dim, "max": width + [1.5 * depth]},
        "fluid": {"boxes": [{"min": [0.0] * dim, "max": width + [depth]}]},
        "dx": dx, "h_over_dx": h_over_dx, "duration": duration,
        "time_step": {"cfl": 0.25, "max": dt_max}, "alpha": alpha,
        "outputs": {"frames": [], "images": False},
    })


def measure(sc: Scene) -> dict[str, float]:
    depth = sc.fluid.boxes[0].max[-1]
    g = abs(sc.gravity_vector[-1])
    sim = Simulation(sc, State.at_rest(build_particles(sc)), alpha=float(sc.alpha))
    f0 = sim.state.kind == FLUID
    top_ids = sim.state.ident[f0 & (sim.state.position[:, -1] > depth - sc.dx)]
    max_speed, max_derr, steps, half_level = 0.0, 0.0, 0, None
    t0 = time.perf_counter()
    while sim.state.time < sc.duration - 1e-9:
        record = sim.step(dt_cap=sc.duration - sim.state.time)
        steps += 1
        max_speed = max(max_speed, record.values["max_speed"])
        max_derr = max(max_derr, record.values["density_error_max"])
        if half_level is None and sim.state.time >= 0.5 * sc.duration:
            half_level = _top_mean(sim, depth, sc.dx)
    wall = time.perf_counter() - t0
    top = sim.state.position[np.isin(sim.state.ident, top_ids), -1]
    f = sim.state.kind == FLUID
    bottom = f & (sim.state.position[:, -1] < sc.dx)
    p_floor = float(np.mean(sim.state.pressure[bottom])) + sc.rho0 * g * 0.5 * sc.dx
    return {
        "steps": steps,
        "wall_s": wall,
        "bottom_pressure_error": abs(p_floor / (sc.rho0 * g * depth) - 1.0),
        "surface_displacement_dx": float(np.max(np.abs(top - (depth - 0.5 * sc.dx)))) / sc.dx,
        "spurious_speed_ratio": max_speed / math.sqrt(g * depth),
        "density_error_max": max_derr,
        "drift_last_half_dx": abs(_top_mean(sim, depth, sc.dx) - half_level) / sc.dx,
    }


def _top_mean(sim: Simulation, depth: float, dx: float) -> float:
    f = sim.state.kind == FLUID
    z = sim.state.position[f, -1]
    return float(np.mean(z[z > depth - dx]))
