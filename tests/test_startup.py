"""Start-up: commands import only what they use (``python -X importtime``).

``hopperid --help`` imports no stage module; ``hopperid modes`` only numpy and the model;
no command imports the review's rerun or the report's matplotlib before it runs. Timing is
left to ``benchmarks/bench_startup.py``; these tests check the cause (what is imported).
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hopperid.cli import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "data" / "models" / "scaled_hopper.toml"
#: Heavy packages a command must not import unless it uses them.
HEAVY = ("rerun", "matplotlib", "dask", "pandas", "scipy.optimize", "control", "pyarrow")


def imported_modules(*args: str) -> set[str]:
    """Modules imported by ``python -X importtime -m hopperid ARGS`` (the command must succeed)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-X", "importtime", "-m", "hopperid", *args], capture_output=True,
                         text=True, cwd=ROOT, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [ln.split("|")[-1].strip() for ln in out.stderr.splitlines() if ln.startswith("import time:")]
    assert lines, "no -X importtime output"
    return set(lines[1:])  # the first line is the header


def loaded(modules: set[str], package: str) -> list[str]:
    return sorted(m for m in modules if m == package or m.startswith(package + "."))


def test_top_level_help_imports_no_stage_and_no_numpy():
    modules = imported_modules("--help")
    for package in ("numpy", "scipy", "mcap", *HEAVY):
        assert not loaded(modules, package), f"hopperid --help imports {loaded(modules, package)[:5]}"
    stages = sorted(m for m in modules if m.startswith("hopperid.") and m not in ("hopperid.cli", "hopperid.errors", "hopperid.__main__"))
    assert not stages, f"hopperid --help imports {stages}"


def test_modes_imports_numpy_and_the_model_only():
    modules = imported_modules("modes", str(MODEL))
    assert "numpy" in modules and "hopperid.model.modes" in modules
    for package in ("scipy", "mcap", *HEAVY):
        assert not loaded(modules, package), f"hopperid modes imports {loaded(modules, package)[:5]}"


def test_ingest_of_an_mcap_log_imports_no_pandas_and_no_scipy():
    modules = imported_modules("ingest", str(ROOT / "data" / "logs" / "chirp.mcap"))
    assert "hopperid.ingest.mcap_file" in modules
    for package in ("scipy", "pandas", "pyarrow", "mcap_ros2", *HEAVY):
        assert not loaded(modules, package), f"hopperid ingest imports {loaded(modules, package)[:5]}"


@pytest.mark.parametrize("command", ["identify", *(pytest.param(c, marks=pytest.mark.slow) for c in ("update", "simulate", "run"))])
def test_stage_commands_do_not_import_review_or_plotting(command):
    modules = imported_modules(command, "--help")
    for package in ("rerun", "matplotlib", "dask", "control"):
        assert not loaded(modules, package), f"hopperid {command} --help imports {loaded(modules, package)[:5]}"


def test_update_imports_no_scipy_optimize_and_no_pandas():
    """The update solves its own least squares: scipy.optimize (0.35 s to import) and pandas
    stay off its path (stepped-sine refinement and pole refinement import scipy.optimize
    when they run; mode pairing is model.assignment's)."""
    modules = imported_modules("update", "--help")
    for package in ("scipy.optimize", "scipy.stats", "pandas", "pyarrow"):
        assert not loaded(modules, package), f"hopperid update imports {loaded(modules, package)[:5]}"


def test_the_updates_modules_import_no_scipy():
    """The update's own modules (problem, solver, reconciliation, diagnosis) import no
    scipy: the gross-error search's chi-square quantile is ``updating.chi2``'s, not
    scipy.special's (0.2 s to import)."""
    code = "import sys, hopperid.experiment.update; print(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, check=True)
    modules = set(out.stdout.split())
    assert "hopperid.updating.reconcile" in modules
    assert not loaded(modules, "scipy"), f"the update's modules import {loaded(modules, 'scipy')[:5]}"


@pytest.mark.slow
def test_update_of_the_bundled_hammer_log_imports_no_scipy(tmp_path):
    """The whole command on a log (reading, FRF, update with its reconciliation and
    diagnosis, the model written) imports no scipy."""
    modules = imported_modules("update", "data/logs/hammer.mcap", "--setup", "data/setup.toml",
                               "--free", "support.c_z,rod.c", "--out", str(tmp_path / "m.toml"))
    assert "hopperid.updating.reconcile" in modules
    assert not loaded(modules, "scipy"), f"hopperid update imports {loaded(modules, 'scipy')[:5]}"


def registered_help(module: str) -> dict[str, str]:
    """``{command: help}`` of the ``add_parser(command, help=...)`` calls in a module's source
    (read with ast: importing every stage's CLI would load rerun, Dask, ...)."""
    source = ROOT / (module.replace(".", "/") + ".py")
    out = {}
    for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_parser":
            helps = [k.value.value for k in node.keywords if k.arg == "help" and isinstance(k.value, ast.Constant)]
            if node.args and isinstance(node.args[0], ast.Constant) and helps:
                out[node.args[0].value] = helps[0]
    return out


def test_top_level_help_lines_are_the_commands_own():
    for command, (module, line) in COMMANDS.items():
        assert registered_help(module).get(command) == line, \
            f"hopperid.cli.COMMANDS[{command!r}] help differs from {module}'s add_parser help"


def test_numpy_windows_and_detrend_equal_scipy_bit_for_bit():
    """frf.spectra computes Hann/boxcar and constant detrending itself (no scipy.signal)."""
    import numpy as np
    import scipy.signal

    from hopperid.frf.spectra import _detrend, _periodic_window

    for n in (1, 2, 3, 8, 1001, 4096):
        for name in ("hann", "boxcar"):
            assert np.array_equal(_periodic_window(name, n), scipy.signal.get_window(name, n, fftbins=True)), (name, n)
    x = np.random.default_rng(1).standard_normal((4, 3, 999)) * 3 + 7
    assert np.array_equal(_detrend(x, "constant"), scipy.signal.detrend(x, axis=-1, type="constant"))


def test_identify_imports_no_scipy():
    """identify's filters, clustering, eigenvalues, pairing, FFTs and refinement are numpy's
    (frf.filters, modal.linkage, model.assignment, modal.lm): identifying the bundled hammer
    log (impact windows, pLSCF, selection, refinement, weak-mode search, LSFD, pairing)
    imports no scipy (ndimage, cluster, spatial, fft, linalg, optimize) and no pandas."""
    modules = imported_modules("identify", "data/logs/hammer.mcap", "--setup", "data/setup.toml")
    assert "hopperid.modal.refine" in modules
    for package in ("scipy", "pandas", "pyarrow"):
        assert not loaded(modules, package), f"hopperid identify imports {loaded(modules, package)[:5]}"


CACHED_RUN = """
import sys
from hopperid.pipeline.cache import cache_key, store_cached
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.run import compute
from hopperid.pipeline.settings import load_pipeline, resolve_logs
settings = load_pipeline("pipelines/scaled_hopper.toml")
logs = resolve_logs(settings)
doc = {"pipeline": {}, "inputs": {}, "modes": [], "verdict": "cached"}
store_cached(sys.argv[1], cache_key(settings, logs), TestResult(doc))
result, hit, _ = compute(settings, logs, None, __import__("pathlib").Path(sys.argv[1]))
assert hit and result.document["verdict"] == "cached", (hit, result.document)
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("scipy", "pandas", "rerun", "mcap")
               or m in ("hopperid.pipeline.stages", "hopperid.experiment", "hopperid.modal"))
print(" ".join(heavy))
"""


def test_a_cache_hit_loads_no_stage(tmp_path):
    """The cache is checked before the stages are imported: a hit loads none of them."""
    out = subprocess.run([sys.executable, "-c", CACHED_RUN, str(tmp_path)], capture_output=True, text=True,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", f"a cached run imports {out.stdout.split()[:8]}"
