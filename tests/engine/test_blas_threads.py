"""`import engine` leaves OpenBLAS one thread, whether numpy was imported before it or not
(a second, busy-waiting BLAS thread took the other vCPU: docs/performance.md)."""

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("numpy_first", [True, False])
def test_one_blas_thread(numpy_first: bool) -> None:
    imports = "import numpy, engine" if numpy_first else "import engine, numpy"
    code = (f"{imports}, json, threadpoolctl; print(json.dumps([p['num_threads'] for p in "
            "threadpoolctl.threadpool_info() if p['user_api'] == 'blas']))")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS",
                                                             "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout) == [1]
