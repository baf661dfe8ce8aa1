"""The cores shared out among a pool's worker processes: each worker's BLAS runs on its share, not on every core.

NumPy and SciPy each load an OpenBLAS that starts one thread per core for a
large enough product. In a pool of as many worker processes as cores, every
worker's BLAS then competes with the others' for the same cores: on 2 cores,
``tcpa-fmi reproduce``'s identification and FRA took up to twice their time
alone. Each worker of a pool calls :func:`share_cores` first, as joblib's
loky does for its workers: the cores divided by the workers, at least one.
A user's own ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` or
``MKL_NUM_THREADS`` wins.
"""

from __future__ import annotations

import os

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""What OpenBLAS, OpenMP and MKL read for their number of threads when they are loaded."""


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """BLAS and OpenMP threads for each of ``workers`` processes on ``cores`` (default: this machine's), >= 1."""
    cores = cores if cores is not None else os.cpu_count() or 1
    return max(1, cores // max(1, workers))


def share_cores(workers: int) -> None:
    """In a worker process of a pool of ``workers``: BLAS and OpenMP on :func:`threads_per_worker` threads.

    The libraries this process loads later read it from :data:`THREAD_VARIABLES`; those loaded
    already (a forked worker's NumPy) are limited through threadpoolctl. Nothing changes if the
    user set any of the variables.
    """
    if any(name in os.environ for name in THREAD_VARIABLES):
        return
    threads = str(threads_per_worker(workers))
    for name in THREAD_VARIABLES:
        os.environ[name] = threads
    from threadpoolctl import threadpool_limits

    threadpool_limits(int(threads))
