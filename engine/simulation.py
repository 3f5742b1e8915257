"""The ISPH time step (method.md "One time step"), on the particles that take part in it.

Choices where method.md leaves one open, with the standard ISPH reason:
- All operators of a step are evaluated at x^n with one neighbour search (Cummins & Rudman
  1999; the second search at x* of Shao & Lo 2003 would double the search cost for a change of
  order dt |u| / h in the weights).
- The relaxed source uses <rho^n> as the seed's eq. (27) does.
- Walls are dummy particles with a mirrored pressure that imposes the projection's Neumann
  condition (engine.walls); only fluid particles are PPE unknowns.
- Free surface: engine.free_surface (detection and Dirichlet value).
- Corrector: x^{n+1} = x^n + dt u^{n+1} (symplectic Euler).
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from engine import active, collisions, free_surface, occlusion, shifting, walls
from engine.effects import Effect, StepContext, build_effects
from engine.kernel import kernel
from engine.neighbours import CellGrid, cell_index, find_neighbours
from engine.operators import divergence, pressure_acceleration
from engine.particles import FLUID, ParticleSet, tank_faces
from engine.ppe.assemble import DIRICHLET, SURFACE, UNKNOWN, WALL, assemble
from engine.ppe.solve import PressureSolver
from engine.scene import Scene
from engine.threads import threads_for, using_threads
from engine.timestep import choose_dt

# Leaving speed, in units of sqrt(g h), above which a wall stops pulling fluid back
# (engine.walls.wall_divergence); 0.1 and 0.3 let the a/dx = 20 dam break blow up or not by
# chance, 0.03 ran it through (RMS 0.049).
U_RELEASE = 0.03
DIAGNOSTICS = (
    "time",
    "dt",
    "ppe_iterations",
    "ppe_residual",
    "ppe_setups",  # AMG hierarchies built in the step (engine.ppe.solve)
    "density_error_max",
    "density_error_mean",
    "kinetic_energy",
    "max_speed",
    "n_fluid",
    "n_free_surface",
    "n_active",
    "n_outside",
)
# How far (in dx) fluid may move before the active walls are chosen again (engine.active; not
# tuned: on Monai at dx 0.05 m with its old lid, 1.5 left 32k of 71k walls active, 3 47k): a
# wider margin re-orders (and rebuilds the AMG hierarchy) less often but keeps more walls.
ACTIVE_MARGIN = 1.5
HOOKS = ("predict", "before_solve", "before_move", "after_move")


@dataclass
class State:
    position: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray
    kind: np.ndarray
    ident: np.ndarray  # (N,) the particle's index in the initial model, kept through re-orderings
    time: float = 0.0
    step: int = 0
    effects: dict = field(default_factory=dict)  # effect name -> its JSON-serialisable state

    @classmethod
    def at_rest(cls, particles: ParticleSet) -> State:
        n, d = particles.position.shape
        return cls(
            position=particles.position.copy(),
            velocity=np.zeros((n, d)),
            pressure=np.zeros(n),
            kind=particles.kind.copy(),
            ident=np.arange(n, dtype=np.int64),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "position": self.position,
            "velocity": self.velocity,
            "pressure": self.pressure,
            "kind": self.kind,
            "ident": self.ident,
        }

    def permute(self, order: np.ndarray) -> None:
        """Re-order the particles, or keep a subset of them (order a subset of indices)."""
        self.position = self.position[order]
        self.velocity = self.velocity[order]
        self.pressure = self.pressure[order]
        self.kind = self.kind[order]
        self.ident = self.ident[order]

    def append(self, position: np.ndarray, velocity: np.ndarray, pressure: np.ndarray,
               kind: int, ident: np.ndarray) -> None:
        self.position = np.concatenate([self.position, position])
        self.velocity = np.concatenate([self.velocity, velocity])
        self.pressure = np.concatenate([self.pressure, pressure])
        self.kind = np.concatenate([self.kind, np.full(len(position), kind, self.kind.dtype)])
        self.ident = np.concatenate([self.ident, ident.astype(self.ident.dtype)])


@dataclass
class StepRecord:
    values: dict[str, float]
    phases: dict[str, float]
    cfl_violated: bool


@dataclass
class Simulation:
    scene: Scene
    state: State
    alpha: float
    particles: ParticleSet | None = None  # the initial model (terrain, wall groups) for effects
    effects: list[Effect] | None = None  # default: the scene's enabled effects
    solver: PressureSolver = field(init=False)

    def __post_init__(self) -> None:
        sc = self.scene
        self.dim = sc.dimensions
        self.h = sc.h
        self.rho0 = sc.rho0
        self.volume = sc.dx**self.dim
        self.mass = self.rho0 * self.volume
        self.eta2 = 0.01 * self.h * self.h
        self.wet_reach = sc.support - 0.95 * sc.dx
        self.wet_ramp = sc.dx  # walls this high above the water near them are dry (walls.py)
        self.rho_lattice = lattice_density(self.dim, sc.dx, self.h, self.rho0)
        self.gravity = np.asarray(sc.gravity_vector, dtype=np.float64)
        self.rho_g = self.rho0 * self.gravity
        self.body_accel = float(np.linalg.norm(self.gravity))
        self.down = self.gravity / self.body_accel if self.body_accel > 0.0 else np.zeros(self.dim)
        self.u_release = U_RELEASE * np.sqrt(self.body_accel * self.h)
        self.beta = sc.free_surface.beta
        self.active_margin = ACTIVE_MARGIN * sc.dx
        margin = (sc.wall_layers + 1) * sc.dx
        self.lo, self.hi = tank_faces(sc)  # where the walls are
        # Fluid beyond a closed side has gone through a wall; beyond an open or inflow side
        # it is the effects' business (removed, or taken into the inflow buffer).
        inflow = sc.effects.inflow.side if sc.effects.inflow is not None else None
        unwalled = set(sc.domain.open_sides) | {inflow}
        self.closed_lo = np.array([-np.inf if f"-{'xyz'[a]}" in unwalled else self.lo[a]
                                   for a in range(self.dim)])
        self.closed_hi = np.array([np.inf if f"+{'xyz'[a]}" in unwalled else self.hi[a]
                                   for a in range(self.dim)])
        self.grid = CellGrid.covering(self.lo - margin, self.hi + margin, sc.support)
        self.solver = PressureSolver(sc.solver.method, sc.solver.rtol, sc.solver.maxiter)
        self.dt_scale = 1.0  # lowered by the watchdog after a blow-up
        if self.effects is None:
            self.effects = build_effects(sc, self.particles)
        self._hooks = {h: [e for e in self.effects if e.overrides(h)] for h in HOOKS}
        self._always_active = tuple(k for e in self.effects for k in e.active_kinds)
        for effect in self.effects:
            effect.attach(self)
        self.rebuild()
        # Until the first search has counted them: the active particles times the lattice
        # sites within a support.
        reach = sc.support / sc.dx
        self._pairs = int(self.n_active * (np.pi * reach**2 if self.dim == 2
                                           else 4.0 / 3.0 * np.pi * reach**3))

    @property
    def diagnostic_names(self) -> tuple[str, ...]:
        extra = tuple(k for e in self.effects for k in e.values(self))
        return DIAGNOSTICS + extra

    def _run_hooks(self, hook: str, ctx: StepContext, phases: dict[str, float],
                   tic: float) -> tuple[bool, float]:
        changed = False
        for effect in self._hooks[hook]:
            changed |= bool(getattr(effect, hook)(self, ctx))
            tic = _lap(phases, effect.name, tic)
        return changed, tic

    # ---- ordering and the active set -------------------------------------------------------
    def rebuild(self) -> None:
        """Re-order particles by cell with the active ones first, and fix the active set."""
        st, grid = self.state, self.grid
        cells = cell_index(st.position, grid.origin, grid.size, grid.shape)
        is_active = active.near_fluid(st.position, st.kind == FLUID,
                                      self.scene.support + self.active_margin)
        if self._always_active:
            is_active |= np.isin(st.kind, self._always_active)
        # Stable sort by (inactive, cell): active particles first, each block in cell order.
        key = np.where(is_active, cells, cells + grid.n_cells)
        order = np.argsort(key, kind="stable")
        st.permute(order)
        self.n_active = int(np.count_nonzero(is_active))
        self._anchor = st.position[: self.n_active].copy()

    def _needs_rebuild(self, pos: np.ndarray, is_fluid: np.ndarray) -> bool:
        return (self._anchor.shape != pos.shape
                or active.moved_beyond(pos, self._anchor, is_fluid, self.active_margin))

    # ---- one step --------------------------------------------------------------------------
    def step(self, dt_cap: float = np.inf) -> StepRecord:
        """One step; dt_cap is the time left to the next output (a frame, the end): the step
        is shortened so that equal steps land on it (see _toward). It runs on one thread or as
        many as the caller set for Numba, by the size of the last step's neighbour list
        (engine.threads)."""
        with using_threads(threads_for(self._pairs)):
            return self._step(dt_cap)

    def _step(self, dt_cap: float) -> StepRecord:
        st, sc = self.state, self.scene
        phases: dict[str, float] = defaultdict(float)
        tic = time.perf_counter()

        n = self.n_active
        pos = st.position[:n]
        is_fluid = st.kind[:n] == FLUID
        if self._needs_rebuild(pos, is_fluid):
            self.rebuild()
            n = self.n_active
            pos = st.position[:n]
            is_fluid = st.kind[:n] == FLUID
        nbrs = find_neighbours(pos, self.grid, self.h, self.mass, ~is_fluid)
        nbrs = occlusion.drop_pairs_across_walls(nbrs, pos, is_fluid, self.h, self.mass, sc.dx,
                                                 walls.AHEAD * sc.dx)
        self._pairs = nbrs.pairs
        rho = nbrs.rho
        tic = _lap(phases, "neighbours", tic)

        vel = st.velocity[:n]
        speed = np.sqrt(np.einsum("ij,ij->i", vel, vel))
        choice = choose_dt(sc, float(speed.max(initial=0.0)), self.body_accel)
        dt = _toward(choice.dt * self.dt_scale, dt_cap)
        ctx = StepContext(n=n, dt=dt, pos=pos, vel=vel, is_fluid=is_fluid, nbrs=nbrs)

        # The wet walls and the free surface depend on positions alone; the predictor's effects
        # see them (the wall friction's eddy viscosity spans the depth to the surface).
        wet = walls.wet_walls(pos, is_fluid, nbrs.indptr, nbrs.nbr, self.wet_reach, self.down,
                              self.wet_ramp)
        free = free_surface.detect(pos, rho, nbrs.rho_wall, is_fluid, self.beta, self.rho_lattice,
                                  nbrs.indptr, nbrs.nbr, nbrs.fij, wet, sc.dx)
        ctx.free, ctx.wet = free, wet

        # Predictor: u* = u + dt g on fluid (plus the effects' terms); walls rest.
        ctx.ustar = vel.copy()
        ctx.ustar[is_fluid] += dt * self.gravity
        tic = _lap(phases, "sums", tic)
        _, tic = self._run_hooks("predict", ctx, phases, tic)
        ustar = ctx.ustar

        div_wall = walls.wall_divergence(pos, vel, is_fluid, wet, nbrs.indptr, nbrs.nbr, nbrs.fij,
                                         self.volume, self.u_release)
        near_surface = active.any_neighbour(nbrs.indptr, nbrs.nbr, free)
        role = np.full(n, UNKNOWN, dtype=np.int8)
        # The free surface is a row of PPE unknowns under the air's p = 0 (engine.ppe.assemble),
        # but at the contact line, where the surface meets a wall, it keeps its Dirichlet value.
        role[free] = SURFACE
        role[walls.beside_wall(pos, is_fluid, free, nbrs.indptr, nbrs.nbr,
                               walls.CONTACT_LINE * sc.dx)] = DIRICHLET
        role[~is_fluid] = WALL
        p_fixed, air = free_surface.surface_pressure(pos, is_fluid, free, nbrs.indptr,
                                                     nbrs.nbr, nbrs.fij, self.rho_g, sc.dx, wet)
        div = divergence(pos, ustar, nbrs.indptr, nbrs.nbr, nbrs.fij, self.volume, is_fluid,
                         div_wall, role == SURFACE, wet)
        source = (self.rho0 / dt) * div
        # Density-invariance part, where the summation density means something: not next to
        # the free surface (truncated support), and measured against the lattice at rest.
        dense = is_fluid & ~near_surface
        source[dense] += self.alpha * (self.rho_lattice - rho[dense]) / (dt * dt)
        # No density relaxation next to the surface either: the packed particles there relaxed
        # at 0.2 whatever the scene's alpha until the surface row became PPE unknowns, and
        # with those unknowns that one-sided relaxation lifted the water (docs/engine.md).
        ctx.role, ctx.p_fixed = role, p_fixed
        tic = _lap(phases, "sums", tic)
        _, tic = self._run_hooks("before_solve", ctx, phases, tic)
        air[role != SURFACE] = 0.0  # after the hooks, which may change roles
        ctx.air = air

        matrix, rhs = assemble(pos, nbrs.indptr, nbrs.nbr, nbrs.fij, source, role, p_fixed,
                               air, self.rho_g, wet, self.volume, self.eta2)
        tic = _lap(phases, "ppe_assembly", tic)
        solved = (role == UNKNOWN) | (role == SURFACE)
        x0 = np.where(solved, st.pressure[:n], p_fixed)  # warm start: the last pressure
        p, stats = self.solver.solve(matrix, rhs, x0, fixed=~solved, labels=st.ident[:n])
        p[role == DIRICHLET] = p_fixed[role == DIRICHLET]
        p[role == WALL] = 0.0
        tic = _lap(phases, "ppe_solve", tic)

        acc = pressure_acceleration(pos, p, nbrs.indptr, nbrs.nbr, nbrs.fij, self.volume, is_fluid,
                                    self.rho_g, self.rho0, wet, air)
        tic = _lap(phases, "sums", tic)

        new_vel = np.where(is_fluid[:, None], ustar + dt * acc, 0.0)
        collisions.stop_fluid_contacts(new_vel, pos, is_fluid, nbrs.indptr, nbrs.nbr,
                                       collisions.COLLISION * sc.dx)
        walls.stop_free_particles(new_vel, vel, pos, free, is_fluid, nbrs.indptr, nbrs.nbr,
                                  nbrs.fij, walls.AHEAD * sc.dx)
        walls.stop_at_contact(new_vel, vel, pos, is_fluid, nbrs.indptr, nbrs.nbr,
                              walls.CONTACT * sc.dx)
        shift = shifting.shift_vectors(pos, new_vel, is_fluid, near_surface, nbrs.indptr,
                                       nbrs.nbr, nbrs.fij, self.volume, self.h, sc.dx, dt)
        tic = _lap(phases, "shifting", tic)
        ctx.pressure, ctx.new_vel, ctx.shift = p, new_vel, shift
        _, tic = self._run_hooks("before_move", ctx, phases, tic)
        st.velocity[:n] = new_vel
        st.position[:n][is_fluid] += dt * new_vel[is_fluid] + shift[is_fluid]
        st.pressure[:n] = p
        st.time += dt
        st.step += 1
        tic = _lap(phases, "update", tic)

        values = self._diagnostics(dt, rho, st.kind[:n] == FLUID, free, dense, new_vel)
        values["ppe_iterations"] = stats.iterations
        values["ppe_residual"] = stats.residual
        values["ppe_setups"] = stats.setup
        changed, tic = self._run_hooks("after_move", ctx, phases, tic)
        if changed:
            self.rebuild()
            tic = _lap(phases, "update", tic)
        for effect in self.effects:
            values.update(effect.values(self))
        return StepRecord(values=values, phases=dict(phases), cfl_violated=choice.violates_cfl)

    def _diagnostics(self, dt, rho, is_fluid, free, dense, vel) -> dict[str, float]:
        err = np.abs(rho[dense] - self.rho_lattice) / self.rho_lattice
        v2 = np.einsum("ij,ij->i", vel[is_fluid], vel[is_fluid])
        fluid_pos = self.state.position[: self.n_active][is_fluid]
        outside = np.any((fluid_pos < self.closed_lo) | (fluid_pos > self.closed_hi), axis=1)
        return {
            "time": self.state.time,
            "dt": dt,
            "density_error_max": float(err.max(initial=0.0)),
            "density_error_mean": float(err.mean()) if err.size else 0.0,
            "kinetic_energy": 0.5 * self.mass * float(v2.sum()),
            "max_speed": float(np.sqrt(v2.max(initial=0.0))),
            "n_fluid": int(np.count_nonzero(is_fluid)),
            "n_free_surface": int(np.count_nonzero(free)),
            "n_active": int(self.n_active),
            "n_outside": int(np.count_nonzero(outside)),
        }

    def active_arrays(self) -> dict[str, np.ndarray]:
        """Fluid and active walls, for frames."""
        n = self.n_active
        return {k: v[:n].copy() for k, v in self.state.arrays().items()}


def lattice_density(dim: int, dx: float, h: float, rho0: float) -> float:
    """Summation density of an undisturbed lattice of spacing dx (1.00006 rho0 for h = dx in
    2-D): the reference of the density-invariance term, so that a lattice at rest has none."""
    reach = int(np.ceil(3.0 * h / dx))
    axis = np.arange(-reach, reach + 1) * dx
    grids = np.meshgrid(*([axis] * dim), indexing="ij")
    r = np.sqrt(sum(g * g for g in grids)).ravel()
    w = np.array([kernel(x, h, dim) for x in r])
    return float(rho0 * dx**dim * w.sum())


def _toward(dt: float, remaining: float) -> float:
    """The step toward an output time `remaining` ahead: the allowed dt, except that the last
    two steps before the output share what is left equally. A lone short step just before the
    output would not do: the relaxed source's alpha (rho0 - rho) / dt^2 makes the velocity
    correction scale as 1 / dt (a 3.6e-5 s step before a frame of a 1e-3 s stream kicked
    particles to 14 m/s). Only the last two steps change, so runs far from an output keep
    their step sequence."""
    if remaining <= dt * (1.0 + 1e-9):  # rounding must not split the last step in two
        return remaining
    if remaining < 2.0 * dt:
        return 0.5 * remaining
    return dt


def _lap(phases: dict[str, float], name: str, tic: float) -> float:
    now = time.perf_counter()
    phases[name] += now - tic
    return now
