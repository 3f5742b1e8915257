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


class BoxList(_Strict):
    boxes: list[Box] = Field(default_factory=list)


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
    model: Literal["laminar"] = "laminar"
    nu: float = Field(default=1e-6, ge=0, allow_inf_nan=False)


class Effects(_Strict):
    viscosity: Viscosity | None = None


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


class Scene(_Strict):
    version: Literal[1] = 1
    name: str = Field(default="scene", min_length=1, max_length=200)
    dimensions: Literal[2, 3]
    domain: Domain
    fluid: BoxList = Field(default_factory=BoxList)
    obstacles: BoxList = Field(default_factory=BoxList)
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
        if not self.fluid.boxes and self.terrain is None:
            raise ValueError("fluid: the scene has no fluid (give fluid.boxes or a terrain)")
        if self.terrain is not None and self.still_water_level is None:
            raise ValueError("still_water_level: required with a terrain")
        if any(s[1] == "z" for s in self.domain.open_sides) and d == 2:
            raise ValueError("domain.open_sides: a 2-D scene has no z sides")
        if any(t > self.duration + 1e-12 for t in self.outputs.frames):
            raise ValueError("outputs.frames: a frame time lies after the duration")
        if self.time_step.max is not None and self.time_step.max > self.duration:
            raise ValueError("time_step.max exceeds the duration")
        return self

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
