"""Independent jobs run at once in forked processes, with their warnings re-issued here.

The one implementation behind ``hopperid identify`` (one test log per job,
:func:`hopperid.experiment.identify.identify_logs`) and the report's figures
(:func:`hopperid.figures.report.make_plots`). Pure-Python work such as reading a log or
drawing a figure does not run in two threads at once; in two processes it does.

This process runs the first share of the jobs; each further share runs in a forked child,
which inherits the jobs (nothing is pickled on the way in) and sends back its results, the
warnings it caught and the exception that stopped it. Afterwards, in job order, each job's
warnings are re-issued here through the caller's filters and the first failed job's
exception is raised, so a run with workers behaves as one without. Where a fork is not
available or not safe (no ``fork`` start method, or another thread running in this
process: a fork copies only the calling thread), every job runs here, in order.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import traceback
import types
import warnings
from collections.abc import Callable, Sequence
from typing import Any

#: One job's outcome: ("ok", result, warnings) or ("error", exception, traceback, warnings),
#: each warning as (message, category, filename, lineno).
Outcome = tuple


def can_fork() -> bool:
    """Whether a child can be forked safely: the ``fork`` start method exists and this
    process runs no other thread."""
    return ("fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def idle_cores(loadavg: str | None = None) -> int:
    """The cores idle right now, this process's own included (at least 1).

    Parameters
    ----------
    loadavg : str, optional
        The text of ``/proc/loadavg`` (read when None); its fourth field counts the running
        tasks, this process included. Unreadable: every core counts as idle.

    Returns
    -------
    int
        ``cpu_count - (running - 1)``, at least 1. A forked worker pays off only on an idle
        core: on a busy machine Linux's per-session CPU shares give the session no more CPU
        for a second process, only its overhead.
    """
    cores = os.cpu_count() or 1
    try:
        if loadavg is None:
            with open("/proc/loadavg") as f:
                loadavg = f.read()
        running = int(loadavg.split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        running = 1
    return max(1, cores - max(running - 1, 0))


def split(weights: Sequence[float], parts: int = 2) -> list[list[int]]:
    """Job indices in ``parts`` shares of about equal weight, heaviest job first, each to
    the lightest share (ties to the last share: the first is this process's, which also
    collects the others).

    Parameters
    ----------
    weights : sequence of float
        Relative cost of each job.
    parts : int
        Number of shares (processes).

    Returns
    -------
    list of list of int
        Each share's job indices, in increasing order.
    """
    shares: list[list[int]] = [[] for _ in range(parts)]
    load = [0.0] * parts
    for k in sorted(range(len(weights)), key=lambda k: -weights[k]):
        side = min(range(parts), key=lambda s: (load[s], -s))
        shares[side].append(k)
        load[side] += weights[k]
    return [sorted(s) for s in shares]


def _sent(message: Warning | str) -> Warning | str:
    """What of a caught warning goes back to the caller: a finding's warning itself (its
    fields survive the process boundary), any other warning's text."""
    from hopperid.findings import FindingWarning

    return message if isinstance(message, FindingWarning) else str(message)


def _run(jobs: Sequence[Callable[[], Any]], indices: Sequence[int]) -> dict[int, Outcome]:
    """The outcomes of ``jobs[k]()`` for ``k`` in ``indices``, in order, up to the first
    that fails."""
    outcomes: dict[int, Outcome] = {}
    for k in indices:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                outcome: Outcome = ("ok", jobs[k]())
            except Exception as exc:  # noqa: BLE001  (raised in the caller, in job order)
                outcome = ("error", exc, traceback.format_exc())
        outcomes[k] = (*outcome, [(_sent(w.message), w.category, w.filename, w.lineno)
                                  for w in caught])
        if outcome[0] == "error":
            break
    return outcomes


def _mapping_proxy(items: dict) -> types.MappingProxyType:
    return types.MappingProxyType(items)


def _child(conn, jobs: Sequence[Callable[[], Any]], indices: Sequence[int]) -> None:
    """A forked child: run its share and send the outcomes back."""
    from multiprocessing.reduction import ForkingPickler

    # read-only mappings (e.g. FrfEstimate.settings) go back as plain copies
    ForkingPickler.register(types.MappingProxyType, lambda m: (_mapping_proxy, (dict(m),)))
    try:
        outcomes = _run(jobs, indices)
        try:
            conn.send(outcomes)
        except Exception:  # noqa: BLE001  (a result or an exception that cannot be pickled)
            conn.send({k: _sendable(k, o, ForkingPickler) for k, o in outcomes.items()})
    except KeyboardInterrupt:   # Ctrl-C reaches the whole process group: the parent says it
        pass
    finally:
        conn.close()


def _sendable(k: int, outcome: Outcome, pickler: Any) -> Outcome:
    """``outcome`` of job ``k`` if it pickles; else an error that says so (an exception as
    its text, a result by the pickling error)."""
    try:
        pickler.dumps(outcome)
        return outcome
    except Exception as exc:  # noqa: BLE001
        if outcome[0] == "error":
            return ("error", RuntimeError(str(outcome[1])), outcome[2], outcome[3])
        return ("error", RuntimeError(f"job {k}: its result cannot be sent back from the forked process "
                                      f"({type(exc).__name__}: {exc})"), "", outcome[2])


def _forked(jobs: Sequence[Callable[[], Any]], shares: list[list[int]]) -> dict[int, Outcome]:
    """Run ``shares[0]`` here and each further share in a forked child; every outcome."""
    ctx = multiprocessing.get_context("fork")
    children = []
    for share in shares[1:]:
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_child, args=(send, jobs, share), daemon=True)
        child.start()
        send.close()
        children.append((receive, child, share))
    outcomes: dict[int, Outcome] = {}
    try:
        # this process's outcomes carry no traceback text: their exceptions carry their own
        outcomes.update({k: ("error", o[1], "", o[3]) if o[0] == "error" else o
                         for k, o in _run(jobs, shares[0]).items()})
        for receive, child, share in children:
            try:
                outcomes.update(receive.recv())
            except EOFError:
                child.join()
                died = RuntimeError(f"the child process running {len(share)} job(s) died "
                                    f"(exit code {child.exitcode})")
                outcomes[share[0]] = ("error", died, "", [])
    except BaseException:  # e.g. KeyboardInterrupt here: the children's work is not wanted
        for _, child, _ in children:
            child.terminate()
        raise
    finally:
        for receive, child, _ in children:
            receive.close()
            child.join()
    return outcomes


def run_jobs(jobs: Sequence[Callable[[], Any]], weights: Sequence[float] | None = None,
             workers: int = 2) -> list[Any]:
    """Every job's result, in order, the jobs split by ``weights`` over up to ``workers``
    processes (this one and forked children) when :func:`can_fork`.

    Parameters
    ----------
    jobs : sequence of callable
        ``job()`` for each job; its result must pickle. Inherited by the children, not sent.
    weights : sequence of float, optional
        Relative cost of each job (default: equal).
    workers : int
        Processes at once, this one included; 1 runs every job here.

    Returns
    -------
    list
        The results in job order.

    Raises
    ------
    Exception
        The first failed job's exception (a child's, with its traceback as the cause),
        after the warnings of the jobs before it were re-issued.
    """
    parts = min(workers, len(jobs))
    if parts < 2 or not can_fork():
        return [job() for job in jobs]
    outcomes = _forked(jobs, split(weights or [1.0] * len(jobs), parts))
    registry: dict = {}  # warnings shown as in one run: each (text, category, line) once
    results = []
    for k in range(len(jobs)):
        kind, value, *rest = outcomes[k]
        for message, category, filename, lineno in rest[-1]:
            warnings.warn_explicit(message, category, filename, lineno, registry=registry)
        if kind == "error":
            if rest[0]:
                raise value from RuntimeError(f"in a forked process:\n{rest[0]}")
            raise value
        results.append(value)
    return results
