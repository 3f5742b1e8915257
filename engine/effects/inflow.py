"""The inflow effect: water entering through one side of the domain from a buffer zone.

The buffer is the strip of full kernel width L (scene.wall_layers * dx) outside the inflow side,
filled with particles on the scene lattice from the bed up to the prescribed surface z_s(t);
a piston (the record gives the velocity) goes on over the surface to the domain's top, a
paddle whose rows above the water are dry walls, so that a wave coming back is reflected and
does not spill over it into the strip (_lattice_buffer).
Buffer particles (kind BUFFER) are walls that move with the prescribed velocity u(t) normal to
the side: the wall condition (engine.walls: mirrored hydrostatic pressure, the relative
velocity in the divergence) makes the buffer a piston that pushes the water inside, and the
water next to the side has full kernel support. Measured against the alternative, buffer
particles as water with a fixed hydrostatic (Dirichlet) pressure: water inside that moved
slower than the stream built up pressure against the fixed buffer pressure and flowed back out
(a 0.3 m/s inflow into still water lost 60 % of what it emitted and blew up within 0.5 s).

The buffer's columns sit at xi_c(t) = s(t) - (c + 1/2) dx (xi the distance into the domain,
s(t) the integral of u, kept in the effect's state with the surface and velocity of the
step), filled on the lattice. A column
whose xi crosses 0 is emitted as fluid particles with the buffer's velocity and pressure. When
the buffer draws back (u < 0, a wave trough) and a column re-enters the strip at the side, it
is held: the water in its slot becomes its particles where they stand, and they move with the
buffer until the column is emitted again or leaves the strip's far end (the held columns and
their particles are part of the state, so rollbacks and resumes keep them). Fluid that reaches
a lattice column is removed. The bed and side walls go on under and beside the buffer
(engine.particles._wall_shell, and `buffer_bed` for terrain).

Surface and velocity (scene.Inflow): constant height/velocity; a series or file of [t, eta] or
[t, eta, u] (linear in time, held after the end when u is given); or a solitary wave,
    eta = A sech^2(k c (t - t0)), k = sqrt(3 A / (4 d^3)), c = sqrt(g (d + A)),
    u = c eta / (d + eta).
When only eta is given, the record is the surface at the side and the velocity comes from the
water inside (engine.effects.inflow_radiation: the outgoing long-wave characteristic; into still
water that is the simple-wave velocity 2 (sqrt(g (d + eta)) - sqrt(g d)), which the record
reports as its u); after the record ends the side radiates.
Heights are above the still-water level, or above the bed when the scene has none; d is the
still depth at the side (the mean over its wet columns). The level is the lattice plane nearest
the scene's: a box of water 5.4 dx deep holds 5 rows, and a buffer filled to 5.4 dx would push
a sixth row into it from eta = 0.1 dx on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.effects import Effect, StepContext
from engine.effects.inflow_radiation import Characteristics
from engine.errors import SceneError
from engine.particles import BUFFER, FLUID

if TYPE_CHECKING:
    from engine.particles import ParticleSet
    from engine.scene import Scene
    from engine.simulation import Simulation

# Samples per second of the tabulated s(t) = int_0^t u.
_S_RATE = 2000.0


def _side_geometry(scene: Scene) -> tuple[int, int, float]:
    """(axis, inward sign, boundary coordinate) of the inflow side."""
    side = scene.effects.inflow.side
    axis = "xyz".index(side[1])
    if axis >= scene.dimensions - 1:
        raise SceneError("effects.inflow.side", f"{side} is not a horizontal side of a "
                         f"{scene.dimensions}-D scene")
    if side[0] == "-":
        return axis, 1, float(scene.domain.min[axis])
    return axis, -1, float(scene.domain.max[axis])


def _transverse_columns(scene: Scene, axis: int) -> np.ndarray:
    """Lattice coordinates of the buffer columns across the side: (m, d - 2) (none in 2-D)."""
    d, dx = scene.dimensions, scene.dx
    if d == 2:
        return np.zeros((1, 0))
    other = 1 - axis
    lo, hi = scene.domain.min[other], scene.domain.max[other]
    count = int(round((hi - lo) / dx))
    return (lo + (np.arange(count) + 0.5) * dx)[:, None]


def _vertical_levels(scene: Scene) -> np.ndarray:
    z0, z1, dx = scene.domain.min[-1], scene.domain.max[-1], scene.dx
    return z0 + (np.arange(int(round((z1 - z0) / dx))) + 0.5) * dx


def _bed_heights(scene: Scene, model: Any, axis: int, inward: int, boundary: float,
                 across: np.ndarray) -> np.ndarray:
    """Ground height under each buffer column: the terrain at the side's first lattice column,
    or the domain floor of a box scene."""
    if model is None:
        return np.full(len(across), float(scene.domain.min[-1]))
    x_edge = boundary + inward * 0.5 * scene.dx
    xy = np.empty((len(across), 2))
    xy[:, axis] = x_edge
    xy[:, 1 - axis] = across[:, 0]
    return np.asarray(model.height_at(xy[:, 0], xy[:, 1]), dtype=np.float64)


def buffer_bed(scene: Scene, model: Any) -> np.ndarray:
    """Terrain wall particles under the buffer strip (box scenes get theirs from the domain
    shell): wall_layers lattice levels under the side's ground height, in each buffer column."""
    d = scene.dimensions
    if model is None:
        return np.zeros((0, d))
    axis, inward, boundary = _side_geometry(scene)
    across = _transverse_columns(scene, axis)
    bed = _bed_heights(scene, model, axis, inward, boundary, across)
    zs = _vertical_levels(scene)
    pts = []
    for m in range(scene.wall_layers):
        xi = -(m + 0.5) * scene.dx
        for j, zb in enumerate(bed):
            top = int(np.searchsorted(zs, zb, side="right"))  # levels at or below the ground
            levels = zs[max(top - scene.wall_layers, 0):top]
            p = np.empty((len(levels), d))
            p[:, axis] = boundary + inward * xi
            p[:, 1 - axis] = across[j, 0]
            p[:, -1] = levels
            pts.append(p)
    return np.concatenate(pts) if pts else np.zeros((0, d))


def solitary_wave(amplitude: float, depth: float, g: float = 9.81) -> tuple[float, float]:
    """Speed c = sqrt(g (d + A)) and wave number k = sqrt(3 A / (4 d^3)) of the solitary wave
    eta = A sech^2(k (x - c t))."""
    return math.sqrt(g * (depth + amplitude)), math.sqrt(3.0 * amplitude / (4.0 * depth**3))


class _Record:
    """eta(t) and u(t) of the inflow, and the travelled distance s(t) = int_0^t u."""

    def __init__(self, scene: Scene, depth: float) -> None:
        spec = scene.effects.inflow
        g = math.sqrt(sum(c * c for c in scene.gravity_vector))
        self.surface_only = False  # only eta given: the buffer's velocity comes from the water
        self.end = math.inf
        if spec.height is not None:
            self._eta = lambda t: np.full_like(np.asarray(t, float), spec.height)
            self._u = lambda t: np.full_like(np.asarray(t, float), spec.velocity)
        elif spec.solitary is not None:
            a, d0, t0 = spec.solitary.amplitude, spec.solitary.depth, spec.solitary.crest_time
            c, k = solitary_wave(a, d0, g)
            self._eta = lambda t: a / np.cosh(k * c * (np.asarray(t, float) - t0)) ** 2
            self._u = lambda t: c * self._eta(t) / (d0 + self._eta(t))
        else:
            rows = spec.series if spec.series is not None else _read_series(spec.file)
            table = np.asarray(rows, dtype=np.float64)
            tt, ee = table[:, 0], table[:, 1]
            self._eta = lambda t: np.interp(t, tt, ee)
            if table.shape[1] == 3:
                uu = table[:, 2]
                self._u = lambda t: np.interp(t, tt, uu)
            else:
                self._u = lambda t: _long_wave_velocity(self._eta(t), depth, g)
                self.surface_only = True
                self.end = float(tt[-1])
        horizon = scene.duration * 1.05 + 1.0
        self.t = np.linspace(0.0, horizon, int(horizon * _S_RATE) + 2)
        u = self._u(self.t)
        self.s = np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(self.t))])
        self.u_max = float(np.abs(u).max())
        self.eta_max = float(self._eta(self.t).max())

    def eta(self, t: float) -> float:
        return float(self._eta(t))

    def u(self, t: float) -> float:
        return float(self._u(t))

    def travelled(self, t: float) -> float:
        return float(np.interp(t, self.t, self.s))


def peak_velocity(scene: Scene, depth: float) -> float:
    """The largest |u| of the scene's inflow record at a side `depth` deep."""
    return _Record(scene, depth).u_max


def _long_wave_velocity(eta: np.ndarray, depth: float, g: float) -> np.ndarray:
    return 2.0 * (np.sqrt(g * np.maximum(depth + eta, 0.0)) - math.sqrt(g * depth))


def _lattice_level(scene: Scene) -> float | None:
    """The still-water level the lattice holds: the plane nearest the scene's (water fills
    whole rows, the box fill those whose centres are below its top), so that the buffer's rows
    and depth are those of the water beside it. A terrain scene's floor is set so that the
    two agree (engine.scene)."""
    swl = scene.still_water_level
    if swl is None:
        return None
    z0, dx = float(scene.domain.min[-1]), scene.dx
    return z0 + math.ceil((swl - z0) / dx - 0.5 - 1e-9) * dx


def _read_series(ref: str) -> list[list[float]]:
    from engine.terrain.model import resolve_path

    path = resolve_path(ref)
    try:
        table = np.loadtxt(path, comments="#", ndmin=2)
    except ValueError as exc:
        raise SceneError("effects.inflow.file", f"{path}: not a table of numbers ({exc})") from None
    if table.shape[1] not in (2, 3) or len(table) < 2 or not np.all(np.isfinite(table)):
        raise SceneError("effects.inflow.file", f"{path}: expected rows of 't eta' or "
                         "'t eta u', finite, at least two")
    if np.any(np.diff(table[:, 0]) <= 0):
        raise SceneError("effects.inflow.file", f"{path}: times must increase")
    return table.tolist()


class Inflow(Effect):
    name = "inflow"
    active_kinds = (BUFFER,)  # the buffer emits whether or not fluid is near it

    def __init__(self, scene: Scene, particles: ParticleSet | None = None) -> None:
        self.scene = scene
        self.dx = scene.dx
        self.dim = scene.dimensions
        self.axis, self.inward, self.boundary = _side_geometry(scene)
        self.length = scene.wall_layers * scene.dx
        self.across = _transverse_columns(scene, self.axis)
        model = particles.terrain if particles is not None else None
        self.bed = _bed_heights(scene, model, self.axis, self.inward, self.boundary, self.across)
        self.levels = _vertical_levels(scene)
        swl = _lattice_level(scene)
        self.base = np.full_like(self.bed, swl) if swl is not None else self.bed
        wet = self.base > self.bed
        depth = float(np.mean(self.base[wet] - self.bed[wet])) if wet.any() else 0.0
        self.record = _Record(scene, depth)
        g = math.sqrt(sum(c * c for c in scene.gravity_vector))
        self.rho_g = scene.rho0 * g
        self.n_initial = len(particles.position) if particles is not None else None
        depth_max = float(np.max(self.base - self.bed)) + self.record.eta_max
        self.forcing_speed = self.record.u_max + math.sqrt(2.0 * g * max(depth_max, 0.0))
        self.characteristics = None
        if self.record.surface_only:
            n_wet = int(wet.sum()) or len(self.bed)
            width = n_wet * scene.dx if self.dim == 3 else 1.0
            self.characteristics = Characteristics(
                depth, g, self.record.end, self.record.eta(self.record.end),
                offset=self.length, strip=2.0 * self.length, width=width, dx=scene.dx,
                dim=self.dim)
            if particles is not None:  # the water at rest is the reference
                self.characteristics.calibrate(self._xi(particles.position), particles.kind)

    # ---- the buffer at time t ----------------------------------------------------------------
    def _first_column(self, s: float) -> int:
        """The first column still in the buffer (xi_c < 0) when the stream has travelled s."""
        return math.floor(s / self.dx - 0.5) + 1

    def _columns(self, s: float) -> np.ndarray:
        """Indices c of the columns in the buffer when the stream has travelled s."""
        last = math.floor((s + self.length) / self.dx - 0.5 + 1e-9)  # xi_c >= -L
        return np.arange(self._first_column(s), last + 1)

    def _particles(self, columns: np.ndarray, s: float, eta: float, *,
                   paddle: bool = False) -> np.ndarray:
        """Lattice particles of the given columns, from the bed to the surface eta, or with
        paddle to the domain's top."""
        surface = np.full_like(self.base, np.inf) if paddle else self.base + eta
        pts = []
        for j in range(len(self.bed)):
            levels = self.levels[(self.levels > self.bed[j]) & (self.levels < surface[j])]
            if not len(levels) or not len(columns):
                continue
            xi = s - (columns + 0.5) * self.dx
            xx, zz = np.meshgrid(self.boundary + self.inward * xi, levels, indexing="ij")
            p = np.empty((xx.size, self.dim))
            p[:, self.axis] = xx.ravel()
            if self.dim == 3:
                p[:, 1 - self.axis] = self.across[j, 0]
            p[:, -1] = zz.ravel()
            pts.append(p)
        return np.concatenate(pts) if pts else np.zeros((0, self.dim))

    def _velocity(self, count: int, u: float) -> np.ndarray:
        v = np.zeros((count, self.dim))
        v[:, self.axis] = self.inward * u
        return v

    def _hydrostatic(self, pts: np.ndarray, eta: float) -> np.ndarray:
        surface = self.base + eta
        j = np.zeros(len(pts), dtype=np.int64)
        if self.dim == 3:  # the particle's column across the side
            j = np.clip(np.rint((pts[:, 1 - self.axis] - self.across[0, 0]) / self.dx), 0,
                        len(self.across) - 1).astype(np.int64)
        return self.rho_g * np.maximum(surface[j] - pts[:, -1], 0.0)

    def _xi(self, pos: np.ndarray) -> np.ndarray:
        return self.inward * (pos[:, self.axis] - self.boundary)

    # ---- hooks ------------------------------------------------------------------------------
    def attach(self, sim: Simulation) -> None:
        st = sim.state
        if self.name not in st.effects:
            next_ident = self.n_initial if self.n_initial is not None else int(st.ident.max()) + 1
            s = self.record.travelled(st.time)
            mine = {"next_ident": int(next_ident), "emitted": 0, "absorbed": 0,
                    "next_column": self._first_column(s), "held": [],
                    "s": s, "eta": self.record.eta(st.time), "u": self.record.u(st.time)}
            if self.characteristics is not None:
                mine["r_minus"] = self.characteristics.still()
            st.effects[self.name] = mine
            self._replace_buffer(sim, emitted=np.zeros((0, self.dim)))

    def _advance(self, sim: Simulation, dt: float) -> tuple[float, float, float]:
        """The buffer's travelled distance s, surface eta and velocity u at the state's time."""
        st, mine = sim.state, sim.state.effects[self.name]
        t = st.time
        law = self.characteristics
        if law is None:
            return self.record.travelled(t), self.record.eta(t), self.record.u(t)
        measured = law.measure(self._xi(st.position), self.inward * st.velocity[:, self.axis],
                               st.kind)
        mine["r_minus"] = law.relax(mine["r_minus"], measured, dt)
        eta, u = law.boundary(mine["r_minus"], t, self.record.eta(t))
        return mine["s"] + 0.5 * (mine["u"] + u) * dt, eta, u

    def _column_of(self, pos: np.ndarray, s: float) -> np.ndarray:
        """The buffer column whose slot holds each position (xi in [xi_c - dx/2, xi_c + dx/2))."""
        return np.floor((s - self._xi(pos)) / self.dx).astype(np.int64)

    def after_move(self, sim: Simulation, ctx: StepContext) -> bool:
        st, mine = sim.state, sim.state.effects[self.name]
        s1, eta1, u1 = self._advance(sim, ctx.dt)
        first = self._first_column(s1)
        kept = (st.kind == BUFFER) & (st.ident >= 0)  # the held columns' particles
        st.position[kept, self.axis] += self.inward * (s1 - mine["s"])
        mine.update(s=s1, eta=eta1, u=u1)
        col = self._column_of(st.position, s1)
        held = np.asarray(mine.get("held", []), dtype=np.int64)
        # Columns [next_column, first) crossed into the domain since the last emission; the
        # count is kept (not recomputed from s at the previous step) so that rounding can
        # never emit a column twice. A held column emits its own particles as fluid.
        crossed = np.arange(mine["next_column"], first)
        emitted = self._particles(crossed[~np.isin(crossed, held)], s1, eta1)
        release = kept & (col < first)
        # After a trough (s falling) the columns [first, next_column) re-enter the buffer, and
        # they are held: the water in their slots becomes their particles, where it stands,
        # moving with the buffer from then on. (Replaced by lattice particles, a re-entering
        # column sat a fraction of dx from the water left beside it: 1.3 m/s in a 4 mm trough
        # at dx 0.02 m, 11 m/s at 0.0125 m.) Fluid that reaches a lattice column is taken out.
        held = np.union1d(held, np.arange(first, mine["next_column"]))
        held = held[(held >= first) & (held <= self._columns(s1)[-1])]
        mine["next_column"] = first
        mine["held"] = held.tolist()
        in_held = np.isin(col, held)
        inside = (st.kind == FLUID) & (col >= first)
        take = inside & in_held
        back = inside & ~in_held
        gone = kept & ~release & ~in_held  # beyond the strip's far end
        fresh = self._lattice_buffer(s1, eta1, held)
        buf = (st.kind == BUFFER) & (st.ident < 0)
        changed = release.any() or take.any() or back.any() or gone.any()
        if not len(emitted) and not changed and int(buf.sum()) == len(fresh):
            st.position[buf] = fresh  # the same particles, moved: no re-ordering needed
            st.velocity[buf | kept] = self._velocity(int((buf | kept).sum()), u1)
            st.pressure[buf | kept] = 0.0
            return False
        n_release = int(release.sum())
        st.kind[release] = FLUID
        st.velocity[release] = self._velocity(n_release, u1)
        st.pressure[release] = self._hydrostatic(st.position[release], eta1)
        mine["emitted"] += n_release
        st.kind[take] = BUFFER
        mine["absorbed"] += int(take.sum()) + int(back.sum())
        st.permute(np.flatnonzero(~(back | gone)))
        hold = (st.kind == BUFFER) & (st.ident >= 0)
        st.velocity[hold] = self._velocity(int(hold.sum()), u1)
        st.pressure[hold] = 0.0
        self._replace_buffer(sim, emitted)
        return True

    def _lattice_buffer(self, s: float, eta: float, held: np.ndarray) -> np.ndarray:
        """Particles of the buffer's lattice columns: those of the strip that are not held.
        A piston (the record gives the velocity) is a paddle to the domain's top: the rows
        above the water are dry walls (engine.walls) until the water rises along them. Filled
        only to the surface, a wave coming back to a piston at rest spilled over it into the
        strip and was taken out: 19 % of a 1 cm pulse at dx 7.5 mm
        (benchmarks/input_reflection.py)."""
        columns = self._columns(s)
        return self._particles(columns[~np.isin(columns, held)], s, eta,
                               paddle=not self.record.surface_only)

    def _replace_buffer(self, sim: Simulation, emitted: np.ndarray) -> None:
        st, mine = sim.state, sim.state.effects[self.name]
        eta, u = mine["eta"], mine["u"]
        st.permute(np.flatnonzero((st.kind != BUFFER) | (st.ident >= 0)))
        if len(emitted):
            ident = np.arange(mine["next_ident"], mine["next_ident"] + len(emitted))
            mine["next_ident"] += len(emitted)
            mine["emitted"] += len(emitted)
            st.append(emitted, self._velocity(len(emitted), u), self._hydrostatic(emitted, eta),
                      FLUID, ident)
        fresh = self._lattice_buffer(mine["s"], eta, np.asarray(mine["held"], dtype=np.int64))
        st.append(fresh, self._velocity(len(fresh), u), np.zeros(len(fresh)), BUFFER,
                  np.full(len(fresh), -1))

    def values(self, sim: Simulation) -> dict[str, float]:
        mine = sim.state.effects.get(self.name, {})
        return {"inflow_emitted": float(mine.get("emitted", 0)),
                "inflow_absorbed": float(mine.get("absorbed", 0)),
                "inflow_eta": float(mine.get("eta", 0.0)),
                "inflow_velocity": float(mine.get("u", 0.0))}

    def summary(self, sim: Simulation) -> dict[str, Any]:
        mine = sim.state.effects[self.name]
        volume = self.dx**self.dim
        return {"side": self.scene.effects.inflow.side, "emitted_particles": mine["emitted"],
                "absorbed_particles": mine["absorbed"],
                "net_volume": (mine["emitted"] - mine["absorbed"]) * volume,
                "max_velocity": self.record.u_max, "max_eta": self.record.eta_max}

    def results(self, sim: Simulation) -> dict[str, np.ndarray]:
        """The record sampled over the run. For a surface-only record its velocity is the
        simple-wave one into still water; what the buffer did, step by step, is in the
        diagnostics inflow_eta and inflow_velocity."""
        t = np.linspace(0.0, self.scene.duration, 201)
        return {"time": t, "eta": self.record._eta(t), "velocity": self.record._u(t)}

