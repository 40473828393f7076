"""Independent jobs split over this process and one forked child (the report's figures).

Drawing a figure is pure Python in matplotlib: threads do not run two at once, a second
process does. The child is forked (it shares the parent's data; nothing is pickled on the
way in), runs its share of the jobs and sends back their results, with any warnings it
caught (re-issued here) or the exception that stopped it (raised here). Where a fork is not
available or not safe (no ``fork`` start method, or other threads running in this process),
or there is one job, every job runs here, in order.
"""

from __future__ import annotations

import multiprocessing
import threading
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any


def can_fork() -> bool:
    """Whether a child can be forked safely: the ``fork`` start method exists and this
    process runs no other thread (a fork copies only the calling thread)."""
    return ("fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def split(weights: Sequence[float]) -> tuple[list[int], list[int]]:
    """Indices of the jobs for this process and for the child: the heaviest first, each to
    the lighter side (the child's side takes ties)."""
    here, there, load = [], [], [0.0, 0.0]
    for k in sorted(range(len(weights)), key=lambda k: -weights[k]):
        side = 0 if load[0] < load[1] else 1
        (here if side == 0 else there).append(k)
        load[side] += weights[k]
    return sorted(here), sorted(there)


def _run(jobs: Sequence[Callable[[], Any]], indices: Sequence[int]) -> tuple[dict, list]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = {k: jobs[k]() for k in indices}
    return out, [(w.category, str(w.message)) for w in caught]


def _child(conn, jobs: Sequence[Callable[[], Any]], indices: Sequence[int]) -> None:
    try:
        conn.send(("ok", *_run(jobs, indices)))
    except BaseException as exc:  # noqa: BLE001  (sent to the parent, raised there)
        try:
            conn.send(("error", exc, traceback.format_exc()))
        except Exception:  # noqa: BLE001  (an exception that cannot be pickled)
            conn.send(("error", RuntimeError(str(exc)), traceback.format_exc()))
    finally:
        conn.close()


def run_jobs(jobs: Sequence[Callable[[], Any]], weights: Sequence[float]) -> list[Any]:
    """Every job's result, in order, the jobs split by ``weights`` (relative costs) between
    this process and a forked child when :func:`can_fork`.

    Raises
    ------
    Exception
        The first job's exception (the child's, with its traceback as the cause).
    """
    if len(jobs) < 2 or not can_fork():
        return [job() for job in jobs]
    here, there = split(weights)
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(send, jobs, there), daemon=True)
    child.start()
    send.close()
    try:
        mine = {k: jobs[k]() for k in here}
        message = receive.recv()
    except EOFError:
        child.join()
        raise RuntimeError(f"the child process running {len(there)} job(s) died "
                           f"(exit code {child.exitcode})") from None
    finally:
        receive.close()
        child.join()
    if message[0] == "error":
        raise message[1] from RuntimeError(f"in the child process:\n{message[2]}")
    _, theirs, caught = message
    for category, text in caught:
        warnings.warn(text, category, stacklevel=2)
    return [mine[k] if k in mine else theirs[k] for k in range(len(jobs))]
