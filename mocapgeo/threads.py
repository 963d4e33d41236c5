"""One BLAS thread per process, set before numpy is first imported.

mocapgeo's hot paths are small dense solves and products (an (M, n) curve, n ~ 60), where BLAS
threads only fight the ``-j`` worker processes: a 62-dimensional closed geodesic ran 10x slower
with threads on a loaded 2-core machine, and the 58 x 58 ``closed`` matrix took 189 s instead of
50 s with two workers.  Worker processes inherit the setting.  A user's own setting wins.
Importing this module imports nothing heavy.
"""

from __future__ import annotations

import os

#: the environment variables that OpenBLAS, OpenMP and MKL read for their thread count
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_blas_thread() -> None:
    """Ask for one BLAS thread unless the environment already says otherwise; effective only if
    called before numpy (and so BLAS) is loaded in this process."""
    for var in BLAS_THREAD_VARS:
        os.environ.setdefault(var, "1")
