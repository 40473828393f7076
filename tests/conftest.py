"""Suite-wide settings, applied before any test module imports numpy.

One BLAS thread, as the command line runs (hopperid/cli.py): the suite's matrices are
small, and OpenBLAS threads on a shared 2-core machine mostly wait for each other.

The suite runs in pytest-xdist workers (``-n auto --dist loadgroup``, pyproject.toml), one
more than the cores (:func:`pytest_xdist_auto_num_workers`). Each worker builds the session
and module fixtures of the tests it is sent, so :func:`pytest_collection_modifyitems`
keeps the tests that share a fixture on one worker: a module's tests together (its module
fixtures), and a folder of :data:`SHARED_FOLDERS` as a whole (the session fixtures of its
conftest: the acceptance campaign's identifications and updates, the bundled run). A
module that shares another folder's fixtures says so with its own ``pytestmark =
pytest.mark.xdist_group(...)``.
"""

import os
from pathlib import Path

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

TESTS = Path(__file__).parent
#: Folders whose conftest holds costly session fixtures: each is one xdist group.
SHARED_FOLDERS = ("acceptance", "pipeline")


#: Most workers ``-n auto`` starts: beyond it each worker's collection (about 6.5 s of CPU)
#: and the largest group (the acceptance folder, about 16 s) bound the wall time anyway.
MAX_WORKERS = 6


def auto_workers(cores: int) -> int:
    """Workers for ``-n auto`` on ``cores`` cores: one more than the cores, at most
    :data:`MAX_WORKERS`.

    Linux gives each runnable process an equal share, and three on two cores run two on
    one core and one on the other: with one other job taking a core, two workers share the
    second one (measured: with a core taken, the suite took about twice one worker's CPU
    time). Three workers then run on both cores, two to a core, and take 3/4 of the
    machine instead of 1/2; on an idle machine the extra worker costs its collection.
    """
    return min(cores + 1, MAX_WORKERS)


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    """``-n auto``: :func:`auto_workers` of the cores this process may run on (``-n
    logical`` and ``PYTEST_XDIST_AUTO_NUM_WORKERS`` keep pytest-xdist's meaning)."""
    if config.option.numprocesses != "auto" or os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return auto_workers(cores or 1)


def xdist_group(path: Path) -> str:
    """The worker group of the tests in ``path``: its folder of :data:`SHARED_FOLDERS`,
    else the module itself."""
    if not path.is_relative_to(TESTS):     # a file collected from elsewhere
        return path.as_posix()
    relative = path.relative_to(TESTS)
    if len(relative.parts) > 1 and relative.parts[0] in SHARED_FOLDERS:
        return relative.parts[0]
    return relative.as_posix()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test with its :func:`xdist_group` unless its module chose one."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(xdist_group(item.path)))
