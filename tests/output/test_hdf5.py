"""The diagnostics of result.h5 after a watchdog rollback (engine.output.hdf5.kept_steps)."""

import numpy as np

from engine.output.hdf5 import kept_steps


def test_the_steps_a_rollback_threw_away_are_not_kept() -> None:
    # Steps to t = 0.3, a rollback to 0.2 (the steps at 0.25 and 0.3 thrown away), then on.
    times = np.array([0.1, 0.2, 0.25, 0.3, 0.25, 0.3, 0.4])
    assert kept_steps(times).tolist() == [True, True, False, False, True, True, True]
    assert kept_steps(np.array([0.1, 0.2])).all()
