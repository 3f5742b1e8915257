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
# Wall seconds per particle per step on one core (2-D, 3-D), measured on small scenes.
SECONDS_PER_PARTICLE_STEP = {2: 4e-6, 3: 1.5e-5}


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
    # Time step from the CFL condition on the fastest expected flow, sqrt(2 g H) for a water
    # column of height H (the tallest fluid box, else the domain height).
    g = math.sqrt(sum(c * c for c in scene.gravity_vector)) or 9.81
    heights = [b.size[-1] for b in scene.fluid.boxes] or [scene.domain.size[-1]]
    u = max(math.sqrt(2 * g * max(heights)), 1e-3)
    if scene.time_step.dt is not None:
        dt = scene.time_step.dt
    else:
        dt = (scene.time_step.cfl or 0.25) * scene.h / u
        if scene.time_step.max is not None:
            dt = min(dt, scene.time_step.max)
    steps_f = scene.duration / dt
    steps = int(min(math.ceil(steps_f), 10**15))
    return Estimate(
        particles=n,
        memory_bytes=int(min(n * BYTES_PER_PARTICLE[d], 2**62)),
        steps=steps,
        wall_seconds=float(min(n * steps_f * SECONDS_PER_PARTICLE_STEP[d], 1e18)),
    )
