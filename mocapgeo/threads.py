"""One BLAS thread per process: mocapgeo's hot paths are small dense solves and products (an
(M, n) curve, n ~ 60), where BLAS threads only fight the worker processes.

Two ways, for two kinds of caller:

- library callers: :mod:`mocapgeo.api` limits the BLAS pools to ``BLAS_THREADS`` with
  ``threadpoolctl`` around each heavy call (restored after), and the distance pool's workers
  limit themselves when they start;
- the command line: :func:`single_blas_thread` sets the environment before numpy is first
  imported.  threadpoolctl cannot replace it there: it only limits libraries already loaded
  in the process that calls it, while the command line's worker processes (the distance and
  loopify pools, a Dask LocalCluster) load BLAS from the environment they inherit, before any
  mocapgeo code runs in them.  A user's own setting wins.

Importing this module imports nothing heavy.
"""

from __future__ import annotations

import os

#: BLAS threads per process
BLAS_THREADS = 1
#: the environment variables that OpenBLAS, OpenMP and MKL read for their thread count
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_blas_thread() -> None:
    """Ask for ``BLAS_THREADS`` unless the environment already says otherwise; effective only
    if called before numpy (and so BLAS) is loaded in this process."""
    for var in BLAS_THREAD_VARS:
        os.environ.setdefault(var, str(BLAS_THREADS))
