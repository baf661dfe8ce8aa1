"""The cores shared out among a pool's worker processes: each worker's BLAS runs on its share, not on every core.

NumPy and SciPy each load an OpenBLAS that starts one thread per core for a
large enough product. In a pool of as many worker processes as cores, every
worker's BLAS then competes with the others' for the same cores: on 2 cores,
``tcpa-fmi reproduce``'s FRA runs (two dot products per period of each
sine) took twice their time alone. Each worker of a pool calls
:func:`share_cores` first, as joblib's loky does with its workers: the cores
divided by the workers, at least one, through :mod:`threadpoolctl`.
"""

from __future__ import annotations

import os


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """BLAS and OpenMP threads for each of ``workers`` processes on ``cores`` (default: this machine's), >= 1."""
    cores = cores if cores is not None else os.cpu_count() or 1
    return max(1, cores // max(1, workers))


def share_cores(workers: int) -> None:
    """In a worker process of a pool of ``workers``: limit BLAS and OpenMP to :func:`threads_per_worker` threads.

    NumPy's and SciPy's BLAS are loaded first (a spawned worker has not imported them yet, and
    threadpoolctl limits the libraries loaded); the limit holds for the process's lifetime.
    """
    import numpy  # noqa: F401  (loads NumPy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (and SciPy's)
    from threadpoolctl import threadpool_limits

    threadpool_limits(threads_per_worker(workers))
