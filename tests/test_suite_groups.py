"""The suite's worker groups (tests/conftest.py): tests that share fixtures run on one
pytest-xdist worker."""

from pathlib import Path
from types import SimpleNamespace

from tests.conftest import MAX_WORKERS, TESTS, pytest_xdist_auto_num_workers, xdist_group


def test_a_module_is_its_own_group_and_shared_folders_are_one():
    assert xdist_group(TESTS / "frf" / "test_sweep.py") == "frf/test_sweep.py"
    assert xdist_group(TESTS / "test_formatting.py") == "test_formatting.py"
    assert xdist_group(TESTS / "acceptance" / "test_bad_input.py") == "acceptance"
    assert xdist_group(TESTS / "pipeline" / "sub" / "test_x.py") == "pipeline"
    assert xdist_group(Path("/elsewhere/test_y.py")) == "/elsewhere/test_y.py"


def test_every_test_is_marked_with_its_group(request):
    (mark,) = request.node.iter_markers("xdist_group")
    assert mark.args == ("test_suite_groups.py",)


def test_the_stages_memo_modules_join_the_pipeline_group():
    from tests.faults import test_full_disk, test_kill

    for module in (test_full_disk, test_kill):
        assert module.pytestmark.args == ("pipeline",)


def _config(numprocesses: str) -> SimpleNamespace:
    return SimpleNamespace(option=SimpleNamespace(numprocesses=numprocesses))


def test_auto_is_one_worker_more_than_the_cores_and_logical_is_xdists(monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_AUTO_NUM_WORKERS", raising=False)
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: {0, 1}, raising=False)
    assert pytest_xdist_auto_num_workers(_config("auto")) == 3
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: set(range(32)), raising=False)
    assert pytest_xdist_auto_num_workers(_config("auto")) == MAX_WORKERS
    assert pytest_xdist_auto_num_workers(_config("logical")) is None
    monkeypatch.setenv("PYTEST_XDIST_AUTO_NUM_WORKERS", "2")
    assert pytest_xdist_auto_num_workers(_config("auto")) is None
