"""Where a benchmark's figures go: one JSON file, its folder made if need be."""

from __future__ import annotations

import json
from pathlib import Path


def write_results(path: Path, payload: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=1))
    print(f"wrote {path}")
