"""Errors the engine raises on purpose; each names what is wrong."""

from __future__ import annotations


class SceneError(ValueError):
    """The scene cannot be simulated as given (beyond schema validation)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


class TerrainError(ValueError):
    """A terrain file or grid is unusable; the message says why."""


class SimulationError(RuntimeError):
    """The run failed numerically after the watchdog's bounded retries."""


class Cancelled(RuntimeError):
    """The caller asked the run to stop (should_stop returned True)."""
