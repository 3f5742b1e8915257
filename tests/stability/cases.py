"""Scenes of the stability cases, shared by tests/stability and benchmarks/stability_long.py
(the same scenes with longer durations or finer spacings).

All are 2-D box scenes (fluid and obstacle boxes), alpha = 0, no viscosity unless stated, no
frames or images unless a case asks for them.
"""

from __future__ import annotations

import math

A = 0.05715  # Martin & Moyce column width (m), as engine.validation.dam_break


def _scene(name: str, domain: list[float], fluid: list[dict], dx: float, duration: float, *,
           obstacles: list[dict] | None = None, dt_max: float = 0.002,
           time_step: dict | None = None, frames: list[float] | None = None,
           **extra) -> dict:
    data = {
        "version": 1, "name": name, "dimensions": len(domain),
        "domain": {"min": [0.0] * len(domain), "max": domain},
        "fluid": {"boxes": fluid},
        "obstacles": {"boxes": obstacles or []},
        "dx": dx, "duration": duration,
        "time_step": time_step or {"cfl": 0.25, "max": dt_max},
        "alpha": 0.0,
        "outputs": {"frames": frames or [], "images": False},
    }
    data.update(extra)
    return data


def still_tank(cells: int = 10, *, dx: float = 0.005, duration: float = 2.0,
               dt_max: float = 0.001, **extra) -> dict:
    """cells x cells of water in a closed tank as wide as the water, half the depth of air."""
    w = cells * dx
    return _scene(f"still-tank-{cells}", [w, 1.5 * w], [{"min": [0, 0], "max": [w, w]}], dx,
                  duration, dt_max=dt_max, **extra)


def dam_break_wall(width_over_dx: int = 10, *, duration: float = 0.5, tank: float = 3.0,
                   height: float = 2.0, wet_bed: int = 0, **extra) -> dict:
    """The Martin & Moyce column (a wide, `height` a high) in a tank only `tank` a long, so
    the surge hits the far wall, runs up it and falls back in a plunging jet; with wet_bed > 0
    the floor ahead of the column is covered by that many layers of still water."""
    dx = A / width_over_dx
    fluid = [{"min": [0, 0], "max": [A, height * A]}]
    if wet_bed:
        fluid.append({"min": [A, 0], "max": [tank * A, wet_bed * dx]})
    return _scene(f"dam-break-wall-{width_over_dx}" + (f"-wet{wet_bed}" if wet_bed else ""),
                  [tank * A, 1.5 * max(height, 2.0) * A], fluid, dx, duration,
                  effects={"viscosity": {"model": "laminar", "nu": 1e-6}}, **extra)


def slope_runup(*, dx: float = 0.005, duration: float = 1.0, column: int = 10,
                height: int = 12, flat: int = 10, steps: int = 6, run: int = 10, **extra) -> dict:
    """A dam-break column (column x height spacings) released onto a flat floor (flat spacings
    long) that ends in a dry 1:10 slope built as a staircase of obstacle boxes, each one spacing
    high and `run` spacings long: the surge tip runs up the slope as a sheet one or two
    particles thick."""
    x0 = (column + flat) * dx
    length = x0 + steps * run * dx
    boxes = [{"min": [x0 + k * run * dx, 0.0], "max": [length, (k + 1) * dx]}
             for k in range(steps)]
    return _scene(f"slope-runup-{column}x{height}", [length, 1.5 * height * dx],
                  [{"min": [0, 0], "max": [column * dx, height * dx]}], dx, duration,
                  obstacles=boxes, **extra)


def gap(*, dx: float = 0.005, duration: float = 0.5, column: int = 10, height: int = 14,
        sill: int = 2, opening: float = 1.5, thickness: int = 2, basin: int = 16,
        basin_level: int = 0, **extra) -> dict:
    """A column of water behind a vertical barrier of two obstacle boxes, one from the floor to
    `sill` spacings and one from the opening's top to the domain top; the opening between them
    is `opening` spacings (less than the kernel support of 3 spacings; on the lattice an opening
    of 1 to 2 spacings leaves one row of fluid sites, filled at the start), so the water is
    squeezed through it into the basin beyond, dry or filled to `basin_level` spacings."""
    x0 = column * dx
    x1 = x0 + thickness * dx
    top = 1.5 * height * dx
    z0 = sill * dx
    z1 = z0 + opening * dx
    boxes = [{"min": [x0, 0.0], "max": [x1, z0]}, {"min": [x0, z1], "max": [x1, top]}]
    # The fluid box covers the barrier: its sites in the opening start filled (those inside
    # the obstacle boxes are removed by the particle model).
    fluid = [{"min": [0, 0], "max": [x1, height * dx]}]
    if basin_level:
        fluid.append({"min": [x1, 0], "max": [x1 + basin * dx, basin_level * dx]})
    return _scene(f"gap-{opening}dx", [x1 + basin * dx, top], fluid, dx, duration,
                  obstacles=boxes, **extra)


def thin_levee(*, dx: float = 0.005, duration: float = 0.6, column: int = 10, height: int = 16,
               gap_before: int = 8, levee_height: int = 22, basin: int = 10,
               basin_level: int = 0, **extra) -> dict:
    """A water column `gap_before` spacings in front of a levee one spacing thick (a single
    column of wall particles: a third of the kernel support), taller than the water, with dry
    land behind it or water `basin_level` spacings deep. With gap_before = 0 the water rests
    against the levee."""
    xl = (column + gap_before) * dx
    top = 1.5 * levee_height * dx
    fluid = [{"min": [0, 0], "max": [column * dx, height * dx]}]
    if basin_level:
        fluid.append({"min": [xl + dx, 0], "max": [xl + dx + basin * dx, basin_level * dx]})
    return _scene("thin-levee", [xl + dx + basin * dx, top], fluid, dx, duration,
                  obstacles=[{"min": [xl, 0.0], "max": [xl + dx, levee_height * dx]}], **extra)


def thin_levee_3d(*, dx: float = 0.005, duration: float = 0.3, column: int = 6, width: int = 4,
                  height: int = 10, basin: int = 6, basin_level: int = 5, **extra) -> dict:
    """Water at rest in 3-D on both sides of a levee one spacing thick across the tank (a
    single layer of wall particles), `height` spacings deep on one side and `basin_level` on
    the other; the tank is `width` spacings wide."""
    xl = column * dx
    top = 1.5 * height * dx
    fluid = [{"min": [0, 0, 0], "max": [xl, width * dx, height * dx]},
             {"min": [xl + dx, 0, 0], "max": [xl + dx + basin * dx, width * dx,
                                              basin_level * dx]}]
    return _scene("thin-levee-3d", [xl + dx + basin * dx, width * dx, top], fluid, dx, duration,
                  obstacles=[{"min": [xl, 0.0, 0.0], "max": [xl + dx, width * dx, top]}],
                  **extra)


def tilted_runup(*, dx: float = 0.005, duration: float = 0.5, column: int = 10,
                 height: int = 12, length: int = 80, slope: float = 0.1, **extra) -> dict:
    """A dam-break column released up a dry 1:10 slope: the floor is a flat wall and gravity is
    tilted by atan(slope) towards -x, so the floor rises 1 in 10 in the direction of the flow
    with no staircase (a lattice-aligned bed); the surge tip thins into a sheet one or two
    particles thick, stops and runs back."""
    theta = math.atan(slope)
    g = [-9.81 * math.sin(theta), -9.81 * math.cos(theta)]
    return _scene(f"tilted-runup-{column}x{height}", [length * dx, 1.5 * height * dx],
                  [{"min": [0, 0], "max": [column * dx, height * dx]}], dx, duration,
                  gravity=g, **extra)


def inflow_levee(*, dx: float = 0.01, duration: float = 1.0, depth: float = 0.06,
                 velocity: float = 1.0, levee_x: float = 0.4, levee_thickness: int = 4,
                 levee_height: float = 0.05, length: float = 0.8, **extra) -> dict:
    """A stream entering a dry channel at -x (the inflow effect, `depth` deep at `velocity`)
    runs into a vertical levee lower than its run-up, overtops it and leaves the domain over the
    open +x end."""
    levee = {"min": [levee_x, 0.0], "max": [levee_x + levee_thickness * dx, levee_height]}
    data = _scene("inflow-levee", [length, 0.3], [], dx, duration, obstacles=[levee],
                  time_step={"cfl": 0.25, "max": 0.002},
                  effects={"inflow": {"side": "-x", "height": depth, "velocity": velocity}},
                  **extra)
    data["domain"]["open_sides"] = ["+x"]
    return data


def open_dam_break(width_over_dx: int = 10, *, duration: float = 0.4, tank: float = 3.0,
                   **extra) -> dict:
    """The Martin & Moyce column in a tank `tank` a long whose far end (+x) is open: the surge
    runs out of the domain and its particles are removed."""
    data = dam_break_wall(width_over_dx, duration=duration, tank=tank, **extra)
    data["name"] = f"open-dam-break-{width_over_dx}"
    data["domain"]["open_sides"] = ["+x"]
    return data


def open_tank(*, dx: float = 0.01, duration: float = 0.5, length: float = 0.4,
              depth: float = 0.08, **extra) -> dict:
    """Still water filling a tank whose +x end is open: it falls out over the edge as a
    free overfall and its particles are removed (the geometry of tests/effects'
    test_open_side_drains_a_tank_and_keeps_the_mass_balance)."""
    data = _scene(f"open-tank-{dx}", [length, 0.2], [{"min": [0, 0], "max": [length, depth]}],
                  dx, duration, time_step={"cfl": 0.25}, **extra)
    data["domain"]["open_sides"] = ["+x"]
    return data
