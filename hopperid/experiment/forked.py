"""Independent jobs run at once in forked processes, with their warnings re-issued here.

The jobs are the tests of :func:`hopperid.experiment.identify.identify_logs` (one log
each): the first runs in this process, the others in forked copies of it (nothing but the
job's index is sent; its result comes back pickled). Warnings a job raises are recorded
and re-issued in this process in job order, through the caller's filters, so a run with
workers warns as one without.
"""

from __future__ import annotations

import types
import warnings
from collections.abc import Callable
from typing import Any

#: The job of the running pool (a forked worker inherits it), None otherwise.
_JOB: Callable[[int], Any] | None = None
_REISSUED: dict = {}  # warning registry of the re-issued warnings (each shown once, as here)


def _mapping_proxy(items: dict) -> types.MappingProxyType:
    return types.MappingProxyType(items)


def _recorded(k: int) -> tuple[Any, list[tuple[str, type, str, int]]]:
    """Job ``k``'s result and the warnings it raised."""
    from multiprocessing.reduction import ForkingPickler

    assert _JOB is not None
    # read-only mappings (e.g. FrfEstimate.settings) go back as plain copies
    ForkingPickler.register(types.MappingProxyType, lambda m: (_mapping_proxy, (dict(m),)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = _JOB(k)
    return result, [(str(w.message), w.category, w.filename, w.lineno) for w in caught]


def map_forked(job: Callable[[int], Any], n: int, workers: int) -> list[Any]:
    """``[job(0), ..., job(n - 1)]``, up to ``workers`` at once (job 0 in this process).

    Parameters
    ----------
    job : callable
        ``job(k)`` for ``k`` in ``range(n)``; its result must pickle. It is inherited by
        the forked workers, not sent.
    n : int
        Number of jobs.
    workers : int
        Processes at once, this one included.

    Returns
    -------
    list
        The results in job order; the first job's error, else the first failed worker's,
        is raised after the others were cancelled or finished.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    global _JOB
    _JOB = job
    try:
        with ProcessPoolExecutor(max(min(workers, n) - 1, 1),
                                 mp_context=multiprocessing.get_context("fork")) as pool:
            futures = [pool.submit(_recorded, k) for k in range(1, n)]
            try:
                results = [_recorded(0)] + [f.result() for f in futures]
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    finally:
        _JOB = None
    for _, caught in results:
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno, registry=_REISSUED)
    return [result for result, _ in results]
