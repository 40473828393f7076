"""Jobs split over this process and forked children (``hopperid.forked``, behind
``hopperid identify`` and the report's figures): results in order, the children's warnings
re-issued here in job order, the first failed job's exception raised here; the same, in one
process, where a fork is not safe (another thread runs, as after some tests)."""

from __future__ import annotations

import os
import warnings

import pytest

from hopperid.forked import can_fork, idle_cores, run_jobs, split

PARENT = os.getpid()


def test_split_balances_the_weights():
    weights = [4, 4, 4, 4, 4, 2, 1, 1]
    here, there = split(weights)
    assert sorted(here + there) == list(range(8))
    assert abs(sum(weights[k] for k in here) - 12) <= 1
    assert split([2, 1]) == [[1], [0]]          # the heavier job to the child
    three = split([3, 3, 3, 1, 1, 1], parts=3)
    assert sorted(sum(three, [])) == list(range(6))
    assert [sum([3, 3, 3, 1, 1, 1][k] for k in s) for s in three] == [4, 4, 4]


def test_results_in_order_from_every_process():
    forked = can_fork()
    pids = run_jobs([os.getpid for _ in range(4)], [1, 1, 1, 1])
    assert len(set(pids)) == (2 if forked else 1) and PARENT in pids
    pids = run_jobs([os.getpid for _ in range(6)], workers=3)
    assert len(set(pids)) == (3 if forked else 1) and PARENT in pids
    assert run_jobs([lambda k=k: k * k for k in range(5)], [5, 4, 3, 2, 1]) == [0, 1, 4, 9, 16]
    assert set(run_jobs([os.getpid] * 3, workers=1)) == {PARENT}


def _warn(text):
    warnings.warn(f"{text} in {'the child' if os.getpid() != PARENT else 'this process'}",
                  UserWarning)
    return os.getpid()


def test_warnings_are_issued_here_in_job_order():
    jobs = [lambda k=k: _warn(f"job {k}") for k in range(4)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pids = run_jobs(jobs, [1, 1, 1, 1])
    where = ["the child" if p != PARENT else "this process" for p in pids]
    assert [str(w.message) for w in caught] == [f"job {k} in {where[k]}" for k in range(4)]


def _fail():
    raise ValueError(f"bad job in {'the child' if os.getpid() != PARENT else 'this process'}")


def test_the_first_failed_jobs_exception_is_raised_here():
    where = "the child" if can_fork() else "this process"
    with pytest.raises(ValueError, match=f"bad job in {where}"):
        run_jobs([_fail, os.getpid], [2, 1])       # the heavier (failing) job to the child
    with pytest.raises(ValueError, match="bad job in this process"):
        run_jobs([os.getpid, _fail], [2, 1])       # the failing job here
    with warnings.catch_warnings(record=True) as caught:  # the warnings before it are kept
        warnings.simplefilter("always")
        with pytest.raises(ValueError):
            run_jobs([lambda: _warn("first"), _fail], [1, 1])
    assert len(caught) == 1 and str(caught[0].message).startswith("first in")


def _unpicklable():
    return lambda: None     # a result that cannot go back through the pipe


def test_a_result_that_cannot_be_sent_back_names_its_job():
    if not can_fork():   # checked when it runs: a test before may leave a thread running
        assert callable(run_jobs([_unpicklable, os.getpid], [2, 1])[0])   # one process: no pipe
        return
    with pytest.raises(RuntimeError, match=r"job 0: its result cannot be sent back from the forked process"):
        run_jobs([_unpicklable, os.getpid], [2, 1])       # the heavier job to the child


def test_one_job_runs_here():
    assert run_jobs([os.getpid], [1]) == [PARENT]


def test_only_idle_cores_are_used(monkeypatch):
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    assert idle_cores("0.50 0.40 0.30 1/250 999") == 2  # only this process runs
    assert idle_cores("3.10 2.00 1.00 4/250 999") == 1  # three others busy
    assert idle_cores("garbage") == 2  # unreadable: every core counts as idle
