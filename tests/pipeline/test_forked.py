"""Jobs split over this process and a forked child: results in order, the child's warnings
re-issued, its exceptions raised here (and the same, in one process, where a fork is not
safe: another thread runs, as after other tests)."""

from __future__ import annotations

import os
import warnings

import pytest

from hopperid.pipeline.forked import can_fork, run_jobs, split


def test_split_balances_the_weights():
    here, there = split([4, 4, 4, 4, 4, 2, 1, 1])
    assert sorted(here + there) == list(range(8))
    assert abs(sum([4, 4, 4, 4, 4, 2, 1, 1][k] for k in here) - 12) <= 1
    assert split([2, 1]) == ([1], [0])          # the heavier job to the child


def test_results_in_order_from_both_processes():
    forked = can_fork()
    pids = run_jobs([os.getpid for _ in range(4)], [1, 1, 1, 1])
    assert len(set(pids)) == (2 if forked else 1) and os.getpid() in pids
    assert run_jobs([lambda k=k: k * k for k in range(5)], [5, 4, 3, 2, 1]) == [0, 1, 4, 9, 16]


def _warn():
    warnings.warn("drawn with a caveat", UserWarning)
    return os.getpid()


def test_child_warnings_are_issued_here():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run_jobs([_warn, _warn], [1, 1])
    assert [str(w.message) for w in caught] == ["drawn with a caveat"] * 2


def _fail():
    raise ValueError(f"bad figure in {'the child' if os.getpid() != PARENT else 'this process'}")


PARENT = os.getpid()


def test_child_exception_is_raised_here():
    where = "the child" if can_fork() else "this process"
    with pytest.raises(ValueError, match=f"bad figure in {where}"):
        run_jobs([_fail, os.getpid], [2, 1])


def test_one_job_runs_here():
    assert run_jobs([os.getpid], [1]) == [os.getpid()]
