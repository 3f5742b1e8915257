"""An ETA from a run's own pace, for when the engine cannot predict one (yet)."""

from __future__ import annotations

import time


class PaceEta:
    """Wall seconds left = wall seconds so far * simulated time left / simulated time done,
    counted from the first report seen (a resumed run starts part-way)."""

    def __init__(self) -> None:
        self.first: tuple[float, float] | None = None  # (simulated time, monotonic clock)

    def eta(self, sim_time: float | None, duration: float) -> float | None:
        if sim_time is None:
            return None
        now = time.monotonic()
        if self.first is None:
            self.first = (sim_time, now)
            return None
        t0, w0 = self.first
        if sim_time <= t0 or now <= w0:
            return None
        return max(0.0, (now - w0) * (duration - sim_time) / (sim_time - t0))
