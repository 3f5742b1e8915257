"""The velocity of an inflow buffer given the surface alone: long-wave characteristics.

A record of surface elevation eta(t) at a side says nothing of the velocity there. The
simple-wave velocity u = 2 (sqrt(g (d + eta)) - sqrt(g d)) is right for a wave entering still
water, but a buffer moving at it is a piston for everything coming back: the wave reflected
from a coast returns and is reflected again, and the water a record brings in stays in the
basin (Monai Valley at dx 0.02 m: the gauges stood 2-3 cm high after 20 s, the laboratory's at
0). Instead the buffer takes the outgoing Riemann invariant R- = u - 2 sqrt(g h) from the water
just inside the side (h its depth, u its velocity into the domain), as the shallow-water
equations do for a subcritical boundary:
- while the record lasts, the surface is the record's, h_b = d + eta(t), and
  u_b = R- + 2 sqrt(g h_b): the record is imposed as the surface, and what comes back from the
  domain passes through the velocity;
- after it ends the side radiates (a Flather-type condition): the incoming invariant is that of
  the record's last state, R+ = 4 sqrt(g h_end) - 2 sqrt(g d), and u_b = (R+ + R-) / 2,
  sqrt(g h_b) = (R+ - R-) / 4.
Into still water both give the simple-wave velocity, so the incident wave is unchanged.

The water inside is measured over the strip L <= xi < 3 L (xi the distance into the domain, L
the buffer's length, the kernel support: the water within L of the buffer is the most
disordered; measured from xi = 0, a 2-D channel at dx = h / 10 read its depth 0.5-1.5 cm low
after a 2 cm pulse and the buffer went on pushing water in after the record had ended) with the
weight sin^2(pi (xi - L) / 2 L): the weights of a lattice's columns sum to exactly L, so still
water reads its depth exactly, and a particle crossing the strip's edges changes the sums
continuously, not by a whole particle's volume. R- is then relaxed over the time a long wave
takes to cross the strip, which keeps the buffer's speed from following particle-scale noise.

Over terrain the strip's water at rest need not stand at the side's depth d: on Monai's
lattice at dx 0.02 m the bed rises under the strip, which holds 38 particles a column where the
side's 7 rows and 6 columns would be 42, so still water read 0.124 m for 0.135 and the buffer
pushed it in at 0.11 m/s (0.26 m^3 of excess water by 10 s). So what the water at rest reads
is taken as still water's invariant, and a wave's is measured from it (`calibrate`; no
correction where the bed is a lattice plane).
"""

from __future__ import annotations

import math

import numpy as np

from engine.particles import FLUID


class Characteristics:
    """The buffer's surface and velocity from the record and the water inside the side."""

    def __init__(self, depth: float, g: float, record_end: float, eta_end: float,
                 offset: float, strip: float, width: float, dx: float, dim: int) -> None:
        self.depth, self.g = depth, g
        self.record_end = record_end
        # The invariant entering once the record has ended: that of its last state.
        still = 2.0 * math.sqrt(g * depth)
        self.r_plus_end = 4.0 * math.sqrt(g * max(depth + eta_end, 0.0)) - still
        self.strip = strip
        self.cell_volume = dx**dim / width  # a particle's volume per unit width of the side
        self.offset = offset
        self.relax_time = strip / math.sqrt(g * max(depth, dx))
        self.rest_error = 0.0

    def calibrate(self, xi: np.ndarray, kind: np.ndarray) -> None:
        """Take what the water at rest (the initial particles) reads as still water's invariant."""
        self.rest_error = 0.0
        self.rest_error = self.still() - self.measure(xi, np.zeros(len(xi)), kind)

    def still(self) -> float:
        """R- of still water at the side's depth."""
        return -2.0 * math.sqrt(self.g * self.depth)

    def measure(self, xi: np.ndarray, normal_velocity: np.ndarray, kind: np.ndarray) -> float:
        """R- of the fluid in the strip offset <= xi < offset + W: its depth from the weighted
        volume, its velocity the weighted mean."""
        inside = (kind == FLUID) & (xi >= self.offset) & (xi < self.offset + self.strip)
        w = np.sin(math.pi * (xi[inside] - self.offset) / self.strip) ** 2
        total = float(w.sum())
        depth = total * self.cell_volume / (0.5 * self.strip)
        u = float(w @ normal_velocity[inside]) / total if total > 0.0 else 0.0
        return u - 2.0 * math.sqrt(self.g * depth) + self.rest_error

    def relax(self, r_minus: float, measured: float, dt: float) -> float:
        return r_minus + (measured - r_minus) * min(1.0, dt / self.relax_time)

    def boundary(self, r_minus: float, t: float, eta_record: float) -> tuple[float, float]:
        """(eta_b, u_b) at the side at time t, given the outgoing invariant r_minus."""
        if t <= self.record_end:
            celerity = math.sqrt(self.g * max(self.depth + eta_record, 0.0))
            return eta_record, r_minus + 2.0 * celerity
        celerity = max(0.25 * (self.r_plus_end - r_minus), 0.0)
        return celerity**2 / self.g - self.depth, 0.5 * (self.r_plus_end + r_minus)
