"""Jobs split over this process and a forked child: results in order, the child's warnings
re-issued, its exceptions raised here."""

from __future__ import annotations

import os
import warnings

import pytest

from hopperid.pipeline.forked import can_fork, run_jobs, split

needs_fork = pytest.mark.skipif(not can_fork(), reason="no safe fork here")


def test_split_balances_the_weights():
    here, there = split([4, 4, 4, 4, 4, 2, 1, 1])
    assert sorted(here + there) == list(range(8))
    assert abs(sum([4, 4, 4, 4, 4, 2, 1, 1][k] for k in here) - 12) <= 1


@needs_fork
def test_results_in_order_from_both_processes():
    pids = run_jobs([os.getpid for _ in range(4)], [1, 1, 1, 1])
    assert len(set(pids)) == 2 and os.getpid() in pids
    assert run_jobs([lambda k=k: k * k for k in range(5)], [5, 4, 3, 2, 1]) == [0, 1, 4, 9, 16]


def _warn():
    warnings.warn("drawn with a caveat", UserWarning)
    return os.getpid()


@needs_fork
def test_child_warnings_are_issued_here():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pids = run_jobs([_warn, _warn], [1, 1])
    assert len(set(pids)) == 2
    assert [str(w.message) for w in caught] == ["drawn with a caveat"] * 2


def _fail():
    if os.getpid() != PARENT:
        raise ValueError("bad figure")
    return 0


PARENT = os.getpid()


@needs_fork
def test_child_exception_is_raised_here():
    with pytest.raises(ValueError, match="bad figure"):
        run_jobs([_fail, _fail], [1, 1])


def test_one_job_runs_here():
    assert run_jobs([os.getpid], [1]) == [os.getpid()]
