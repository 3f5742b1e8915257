"""Cost estimates for a scene: particles, memory, predicted wall time.

The particle count is the engine's own (`engine.particles.estimate_particle_count`); memory
and time are rough per-particle figures, good for "minutes or hours?", not for billing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from engine.errors import SceneError, TerrainError
from engine.scene import Scene

# Bytes per particle: fields, neighbour lists and the pressure matrix row (3-D has ~4x the
# neighbours of 2-D).
BYTES_PER_PARTICLE = {2: 1_000, 3: 4_000}
# Wall seconds per particle per step (2-D, 3-D) plus a fixed cost per step (Python, solver
# setup) that dominates small scenes: a 476-particle 2-D tank takes ~11 ms a step.
SECONDS_PER_PARTICLE_STEP = {2: 4e-6, 3: 1.5e-5}
SECONDS_PER_STEP = 0.01


@dataclass(frozen=True)
class Estimate:
    particles: int
    memory_bytes: int
    steps: int
    wall_seconds: float


def particle_count(scene: Scene) -> int:
    """Raises SceneError when the count cannot be computed (e.g. absurd dx)."""
    try:
        from engine.particles import estimate_particle_count
    except ImportError:  # an engine without the helper: fluid and domain lattice only
        return _fallback_count(scene)
    try:
        return int(estimate_particle_count(scene))
    except ImportError:  # a part it needs (e.g. the terrain model) has not landed yet
        return _fallback_count(scene)
    except (OverflowError, MemoryError, ValueError) as exc:
        if isinstance(exc, SceneError | TerrainError):
            raise
        raise SceneError("dx", "the particle count is too large to compute; increase dx") from None


def _fallback_count(scene: Scene) -> int:
    d = scene.dimensions
    fluid = sum(math.prod(b.size) for b in scene.fluid.boxes) / scene.dx**d
    lo_hi = [s + 2 * scene.wall_layers * scene.dx for s in scene.domain.size]
    walls = (math.prod(lo_hi) - math.prod(scene.domain.size)) / scene.dx**d
    total = fluid + walls
    if not math.isfinite(total) or total > 1e15:
        raise SceneError("dx", "the particle count is too large to compute; increase dx")
    return int(total)


def estimate(scene: Scene) -> Estimate:
    n = particle_count(scene)
    d = scene.dimensions
    # Time step from the CFL condition on the expected flow speed, the long-wave speed
    # sqrt(g H) for a water column of height H (the tallest fluid box, else the domain height).
    g = math.sqrt(sum(c * c for c in scene.gravity_vector)) or 9.81
    heights = [b.size[-1] for b in scene.fluid.boxes] or [scene.domain.size[-1]]
    u = max(math.sqrt(g * max(heights)), 1e-3)
    ts = scene.time_step
    if ts.dt is not None:
        dt = ts.dt
    else:
        # The engine's bounds: CFL on the flow speed, body force, viscosity.
        dt = min((ts.cfl or 0.25) * scene.h / u, ts.force * math.sqrt(scene.h / g))
        if scene.nu > 0:
            dt = min(dt, ts.viscous * scene.h**2 / scene.nu)
        if ts.max is not None:
            dt = min(dt, ts.max)
    steps_f = scene.duration / dt
    steps = int(min(math.ceil(steps_f), 10**15))
    return Estimate(
        particles=n,
        memory_bytes=int(min(n * BYTES_PER_PARTICLE[d], 2**62)),
        steps=steps,
        wall_seconds=float(min(steps_f * (SECONDS_PER_STEP + n * SECONDS_PER_PARTICLE_STEP[d]),
                               1e18)),
    )
