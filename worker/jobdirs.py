"""Where a job's files live, and publishing an attempt's results.

    DATA_DIR/jobs/<id>/checkpoint.h5        engine checkpoint; the next attempt resumes from it
    DATA_DIR/jobs/<id>/checkpoint.h5.frames frames the engine staged before the checkpoint
    DATA_DIR/jobs/<id>/attempts/<n>-<slot>/ one attempt's output, written by the engine
    DATA_DIR/jobs/<id>/result/              the published result (result.h5, report.json, images/)

An attempt writes only into its own directory; publishing is one rename, so readers see either
no result or a complete one, and a duplicate run (a worker that lost its lease but finished
anyway) cannot mix its files into another's.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path


def job_dir(jobs_dir: Path, job_id: str) -> Path:
    return jobs_dir / job_id


def result_dir(jobs_dir: Path, job_id: str) -> Path:
    return job_dir(jobs_dir, job_id) / "result"


def checkpoint_path(jobs_dir: Path, job_id: str) -> Path:
    return job_dir(jobs_dir, job_id) / "checkpoint.h5"


def attempt_dir(jobs_dir: Path, job_id: str, attempt: int, slot: str) -> Path:
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", slot)
    return job_dir(jobs_dir, job_id) / "attempts" / f"{attempt}-{safe}"


def publish(attempt: Path, result: Path) -> bool:
    """Rename the attempt's directory into place; False if a result was already published."""
    try:
        os.rename(attempt, result)
    except OSError:
        if result.exists():
            shutil.rmtree(attempt, ignore_errors=True)
            return False
        raise
    return True


def clean_after_final(jobs_dir: Path, job_id: str) -> None:
    """Drop what only a further attempt would need."""
    d = job_dir(jobs_dir, job_id)
    shutil.rmtree(d / "attempts", ignore_errors=True)
    for p in d.glob("checkpoint*"):  # the checkpoint and the engine's staged frames beside it
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
