"""The scene: one versioned, validated description of a simulation job.

Shared by the CLI, the HTTP API and the workers. Every field is checked here, before any job
is queued, and an error names the field (pydantic's `loc`) and the reason.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

SIDES = ("-x", "+x", "-y", "+y", "-z", "+z")

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Vector = list[Annotated[float, Field(allow_inf_nan=False)]]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Box(_Strict):
    min: Vector
    max: Vector

    @model_validator(mode="after")
    def _ordered(self) -> Box:
        if len(self.min) != len(self.max):
            raise ValueError("min and max must have the same number of components")
        if any(a >= b for a, b in zip(self.min, self.max, strict=True)):
            raise ValueError("every component of max must exceed the one of min")
        return self

    def contains_box(self, other: Box, tol: float = 1e-12) -> bool:
        return all(
            lo - tol <= olo and ohi <= hi + tol
            for lo, hi, olo, ohi in zip(self.min, self.max, other.min, other.max, strict=True)
        )

    @property
    def size(self) -> list[float]:
        return [b - a for a, b in zip(self.min, self.max, strict=True)]


class Domain(Box):
    open_sides: list[Literal["-x", "+x", "-y", "+y", "-z", "+z"]] = Field(
        default_factory=list,
        description="Sides through which particles may leave; all others are closed walls.",
    )


class Breakable(_Strict):
    """A structure fails where the pressure averaged over a patch of its surface (square, side
    `patch` metres) stays above `pressure` (Pa) for `duration` seconds."""

    pressure: PositiveFloat
    duration: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    patch: PositiveFloat


class Obstacle(Box):
    """A solid box; named, it can carry loads or be breakable."""

    name: str | None = Field(default=None, min_length=1, max_length=100)
    breakable: Breakable | None = None


class BoxList(_Strict):
    boxes: list[Box] = Field(default_factory=list)


class ObstacleList(_Strict):
    boxes: list[Obstacle] = Field(default_factory=list)


class TimeStep(_Strict):
    """Either an adaptive step (cfl, with `max` as the cap) or a fixed `dt`."""

    cfl: float | None = Field(default=None, gt=0, le=1.0)
    max: PositiveFloat | None = None
    dt: PositiveFloat | None = None
    viscous: float = Field(default=0.125, gt=0, le=1.0, description="C_visc in C h^2 / nu")
    force: float = Field(default=0.25, gt=0, le=1.0, description="C_f in C sqrt(h / |a|)")

    @model_validator(mode="after")
    def _one_policy(self) -> TimeStep:
        if self.dt is not None and self.cfl is not None:
            raise ValueError("give either a fixed 'dt' or an adaptive 'cfl', not both")
        return self

    @property
    def fixed(self) -> bool:
        return self.dt is not None


class Viscosity(_Strict):
    """Laminar viscosity nu, or "sps": nu plus a Smagorinsky sub-particle-scale eddy viscosity
    (C_s dx)^2 |S| (Gotoh, Shibahara & Sakai 2001; Lo & Shao 2002)."""

    model: Literal["laminar", "sps"] = "laminar"
    nu: float = Field(default=1e-6, ge=0, allow_inf_nan=False)
    smagorinsky: float = Field(default=0.12, gt=0, le=0.5, description="C_s of the sps model")


class WallFriction(_Strict):
    """The shear of the boundary layer on the water next to walls, from the law of the wall
    (engine.effects.wall_friction); walls are free-slip without it."""

    roughness: float = Field(default=0.0, ge=0, allow_inf_nan=False,
                             description="equivalent sand-grain roughness k_s in m; 0: smooth")
    wall_layer: bool = Field(default=False, description=(
        "carry the stress up through the depth by the wall layer's eddy viscosity "
        "(engine.effects.wall_layer); validated on the laboratory dam break only"))


class Solitary(_Strict):
    """A solitary wave of the given amplitude on still water of the given depth, its crest at
    the inflow side at time `crest_time`."""

    amplitude: PositiveFloat
    depth: PositiveFloat
    crest_time: float = Field(default=0.0, allow_inf_nan=False)


HorizontalSide = Literal["-x", "+x", "-y", "+y"]


class Inflow(_Strict):
    """Water entering through one side of the domain, from a buffer zone of particles that
    move with a prescribed velocity up to a prescribed surface (engine.effects.inflow).

    One of: a constant stream (`height`, `velocity`); a `series` of [t, eta] or [t, eta, u]
    rows; a `file` with those columns; a `solitary` wave. `height` and eta are surface
    elevations above the still-water level (above the bed at that side when the scene has no
    still-water level). Velocities point into the domain; when only eta is given, u follows
    from long-wave theory, u = 2 (sqrt(g (d + eta)) - sqrt(g d)) with d the still depth."""

    side: HorizontalSide
    height: float | None = Field(default=None, allow_inf_nan=False)
    velocity: float | None = Field(default=None, allow_inf_nan=False)
    series: list[list[Annotated[float, Field(allow_inf_nan=False)]]] | None = None
    file: str | None = Field(default=None, min_length=1)
    solitary: Solitary | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Inflow:
        given = [name for name in ("series", "file", "solitary")
                 if getattr(self, name) is not None]
        if self.height is not None or self.velocity is not None:
            if self.height is None or self.velocity is None:
                raise ValueError("a constant inflow needs both 'height' and 'velocity'")
            given.append("height/velocity")
        if len(given) != 1:
            raise ValueError("give exactly one of height/velocity, series, file or solitary"
                             + (f" (got {', '.join(given)})" if given else ""))
        if self.series is not None:
            if len(self.series) < 2:
                raise ValueError("series: at least two rows [t, eta] or [t, eta, u]")
            widths = {len(row) for row in self.series}
            if not widths <= {2, 3} or len(widths) != 1:
                raise ValueError("series: every row is [t, eta] or every row is [t, eta, u]")
            times = [row[0] for row in self.series]
            if any(b <= a for a, b in zip(times, times[1:], strict=False)):
                raise ValueError("series: times must increase")
        return self


class Gauge(_Strict):
    name: str = Field(min_length=1, max_length=100)
    at: Vector = Field(description="horizontal position: [x] in 2-D, [x, y] in 3-D")


class Gauges(_Strict):
    """Water-surface elevation and depth-averaged velocity at fixed horizontal points."""

    points: list[Gauge] = Field(min_length=1)
    interval: PositiveFloat = Field(default=0.05, description="sampling interval, s")


class Loads(_Strict):
    """Pressure force and moment time series on named targets: a closed domain side
    ("-x", "+x", ...), a named obstacle box, or a structure."""

    targets: list[str] = Field(min_length=1)
    interval: PositiveFloat = Field(default=0.05, description="sampling interval, s")


class LeveeFailure(_Strict):
    """Breakable structures (a structure or named obstacle with `breakable` set) whose wall
    particles turn into fluid where the pressure on them, averaged over a patch, stays above
    the threshold for the given duration."""

    structures: list[str] = Field(min_length=1)


class Effects(_Strict):
    viscosity: Viscosity | None = None
    wall_friction: WallFriction | None = None
    inflow: Inflow | None = None
    gauges: Gauges | None = None
    loads: Loads | None = None
    levee_failure: LeveeFailure | None = None


class FreeSurface(_Strict):
    """Free-surface particles (Dirichlet p = 0) are those whose summed density is below
    beta * rho0 (number-density criterion, as in Shao & Lo 2003 / MPS)."""

    beta: float = Field(default=0.95, gt=0.5, lt=1.0)


class Solver(_Strict):
    """Pressure Poisson solver settings."""

    method: Literal["auto", "amg", "cg"] = "auto"
    rtol: float = Field(default=1e-6, gt=0, lt=1)
    maxiter: int = Field(default=500, gt=0)


class Outputs(_Strict):
    frames: list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] = Field(default_factory=list)
    images: bool = True


class Terrain(_Strict):
    stl: str = Field(min_length=1, description="Path to an STL file, or an uploaded terrain id")


class Structure(_Strict):
    name: str = Field(min_length=1)
    stl: str = Field(min_length=1)
    breakable: Breakable | None = None


class Scene(_Strict):
    version: Literal[1] = 1
    name: str = Field(default="scene", min_length=1, max_length=200)
    dimensions: Literal[2, 3]
    domain: Domain
    fluid: BoxList = Field(default_factory=BoxList)
    obstacles: ObstacleList = Field(default_factory=ObstacleList)
    terrain: Terrain | None = None
    still_water_level: float | None = Field(default=None, allow_inf_nan=False)
    structures: list[Structure] = Field(default_factory=list)
    dx: PositiveFloat
    h_over_dx: float = Field(default=1.0, ge=0.9, le=1.6)
    duration: PositiveFloat
    time_step: TimeStep = Field(default_factory=lambda: TimeStep(cfl=0.25))
    alpha: float | Literal["auto"] = "auto"
    rho0: PositiveFloat = 1000.0
    gravity: Vector | None = None
    effects: Effects = Field(default_factory=Effects)
    free_surface: FreeSurface = Field(default_factory=FreeSurface)
    solver: Solver = Field(default_factory=Solver)
    outputs: Outputs = Field(default_factory=Outputs)

    @model_validator(mode="before")
    @classmethod
    def _water_level_on_a_lattice_plane(cls, data: object) -> object:
        """With a terrain, lower the domain's floor (by less than dx) so that the still-water
        level lies on a lattice plane: the water fills whole lattice rows, so its surface (the
        top row's centre plus dx / 2) is otherwise the level rounded to the lattice, up to dx / 2
        off. Monai at dx = 0.02 m (floor 0.15 m under the level) stood 1 cm low, a third of the
        depth of its shelf. The terrain's own height is voxelised either way, within dx / 2.
        Malformed input is left to the field validators."""
        try:
            zmin, swl, dx = data["domain"]["min"][2], data["still_water_level"], data["dx"]
            if data.get("terrain") is None or not (dx > 0 and zmin < swl):
                return data
            rows = math.ceil((swl - zmin) / dx - 1e-9)
        except (TypeError, KeyError, IndexError, ValueError, OverflowError):
            return data
        floor = swl - rows * dx
        if floor < zmin - 1e-9 * dx:
            data = {**data, "domain": {**data["domain"],
                                       "min": [*data["domain"]["min"][:2], floor]}}
        return data

    @field_validator("alpha")
    @classmethod
    def _alpha_range(cls, v: float | str) -> float | str:
        if isinstance(v, float | int) and not (0.0 <= v <= 1.0):
            raise ValueError("alpha must be in [0, 1] or 'auto'")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Scene:
        d = self.dimensions
        if len(self.domain.min) != d:
            raise ValueError(f"domain: vectors must have {d} components (dimensions = {d})")
        for group in ("fluid", "obstacles"):
            for k, box in enumerate(getattr(self, group).boxes):
                if len(box.min) != d:
                    raise ValueError(f"{group}.boxes[{k}]: vectors must have {d} components")
                if not self.domain.contains_box(box):
                    raise ValueError(f"{group}.boxes[{k}] lies (partly) outside the domain")
        if self.gravity is not None and len(self.gravity) != d:
            raise ValueError(f"gravity must have {d} components")
        if not self.fluid.boxes and self.terrain is None and self.effects.inflow is None:
            raise ValueError("fluid: the scene has no fluid (give fluid.boxes, a terrain or an "
                             "inflow)")
        if self.terrain is not None and self.still_water_level is None:
            raise ValueError("still_water_level: required with a terrain")
        if any(s[1] == "z" for s in self.domain.open_sides) and d == 2:
            raise ValueError("domain.open_sides: a 2-D scene has no z sides")
        if any(t > self.duration + 1e-12 for t in self.outputs.frames):
            raise ValueError("outputs.frames: a frame time lies after the duration")
        if self.time_step.max is not None and self.time_step.max > self.duration:
            raise ValueError("time_step.max exceeds the duration")
        self._check_names()
        self._check_effects()
        return self

    def _check_names(self) -> None:
        names = [b.name for b in self.obstacles.boxes if b.name] + [s.name for s in self.structures]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"obstacles/structures: names must be unique ({', '.join(dup)})")
        if any(n in SIDES for n in names):
            raise ValueError("obstacles/structures: a name may not be a side name like '+x'")

    def _check_effects(self) -> None:
        fx, d = self.effects, self.dimensions
        if fx.inflow is not None and fx.inflow.side in self.domain.open_sides:
            raise ValueError("effects.inflow.side: the inflow side cannot also be open")
        if fx.gauges is not None:
            for k, g in enumerate(fx.gauges.points):
                if len(g.at) != d - 1:
                    raise ValueError(f"effects.gauges.points[{k}].at: {d - 1} components")
                if not all(lo <= c <= hi for c, lo, hi in
                           zip(g.at, self.domain.min, self.domain.max, strict=False)):
                    raise ValueError(f"effects.gauges.points[{k}] lies outside the domain")
        named = {b.name: b for b in self.obstacles.boxes if b.name}
        named.update({s.name: s for s in self.structures})
        if fx.loads is not None:
            closed = [s for s in SIDES[: 2 * d] if s not in self.domain.open_sides]
            for t in fx.loads.targets:
                if t not in named and t not in closed:
                    raise ValueError(f"effects.loads.targets: {t!r} is neither a closed side "
                                     "nor a named obstacle or structure")
        if fx.levee_failure is not None:
            for t in fx.levee_failure.structures:
                if t not in named:
                    raise ValueError(f"effects.levee_failure.structures: no structure {t!r}")
                if named[t].breakable is None:
                    raise ValueError(f"effects.levee_failure.structures: {t!r} has no "
                                     "'breakable' settings")

    # Derived quantities used across the engine
    @property
    def h(self) -> float:
        return self.h_over_dx * self.dx

    @property
    def support(self) -> float:
        """Kernel support radius: the quintic spline vanishes beyond 3h."""
        return 3.0 * self.h

    @property
    def gravity_vector(self) -> list[float]:
        if self.gravity is not None:
            return list(self.gravity)
        return [0.0] * (self.dimensions - 1) + [-9.81]

    @property
    def wall_layers(self) -> int:
        """Layers of wall particles so that fluid next to a wall has full kernel support."""
        return math.ceil(self.support / self.dx - 1e-9)

    @property
    def nu(self) -> float:
        return self.effects.viscosity.nu if self.effects.viscosity is not None else 0.0


def load_scene(data: dict | str | bytes) -> Scene:
    """Parse and validate a scene from a dict or JSON text."""
    if isinstance(data, str | bytes):
        return Scene.model_validate_json(data)
    return Scene.model_validate(data)
