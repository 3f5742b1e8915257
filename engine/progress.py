"""What a running simulation tells its caller: progress reports and the final result."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Progress:
    time: float  # simulated time reached (s)
    duration: float  # simulated time asked for (s)
    step: int
    wall_elapsed: float  # wall seconds since this attempt started
    eta_s: float | None  # predicted wall seconds to finish, None until measurable

    @property
    def fraction(self) -> float:
        return min(1.0, self.time / self.duration) if self.duration > 0 else 1.0


@dataclass
class Result:
    out_dir: Path | None
    report: dict
    files: dict[str, Path] = field(default_factory=dict)  # name -> path (result.h5, report.json...)
