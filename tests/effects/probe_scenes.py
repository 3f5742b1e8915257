"""Small scenes and a stepping helper for the gauge, load and levee-failure tests."""

from __future__ import annotations

from collections.abc import Callable

from engine.particles import build_particles
from engine.scene import Scene
from engine.simulation import Simulation, State
from engine.validation import still_tank

RHO_G = 1000.0 * 9.81


def with_effects(scene: Scene, **effects: dict) -> Scene:
    data = scene.model_dump(mode="json")
    data["effects"].update(effects)
    return Scene.model_validate(data)


def tank(dim: int = 2, **effects: dict) -> Scene:
    """The validation still tank: 2-D 20 x 20 particles of dx = 5 mm (H = 0.1 m), 3-D
    8 x 8 x 10 of dx = 1 cm (H = 0.1 m)."""
    if dim == 2:
        sc = still_tank.scene(2, cells=20, depth_cells=20, dx=0.005, duration=1.0,
                              dt_max=0.002)
    else:
        sc = still_tank.scene(3, cells=8, depth_cells=10, dx=0.01, duration=1.0, dt_max=0.002)
    return with_effects(sc, **effects)


def levee(pressure: float, duration: float, **effects: dict) -> Scene:
    """2-D: water 0.08 m deep held by a dam 0.02 m thick and 0.1 m high at x = 0.08 m, dry
    floor behind it to x = 0.2 m; the dam breaks in square patches of 0.02 m."""
    return Scene.model_validate({
        "version": 1, "name": "levee", "dimensions": 2,
        "domain": {"min": [0, 0], "max": [0.2, 0.12]},
        "fluid": {"boxes": [{"min": [0, 0], "max": [0.08, 0.08]}]},
        "obstacles": {"boxes": [{"min": [0.08, 0], "max": [0.1, 0.1], "name": "dam",
                                 "breakable": {"pressure": pressure, "duration": duration,
                                               "patch": 0.02}}]},
        "dx": 0.005, "duration": 1.0, "time_step": {"cfl": 0.25, "max": 0.002}, "alpha": 0.0,
        "effects": {"levee_failure": {"structures": ["dam"]}, **effects},
        "outputs": {"frames": [], "images": False},
    })


def simulate(scene: Scene) -> Simulation:
    particles = build_particles(scene)
    return Simulation(scene, State.at_rest(particles), alpha=float(scene.alpha),
                      particles=particles)


def run_until(sim: Simulation, t_end: float,
              stop: Callable[[Simulation], bool] | None = None) -> None:
    """Step to t_end (or until stop(sim)); no step may blow up."""
    while sim.state.time < t_end - 1e-9:
        values = sim.step(dt_cap=t_end - sim.state.time).values
        assert values["n_outside"] == 0 and values["max_speed"] < 10.0
        if stop is not None and stop(sim):
            return


def effect(sim: Simulation, name: str):  # noqa: ANN201 - any Effect subclass
    return next(e for e in sim.effects if e.name == name)
