"""``hopperid.run``: one test from a pipeline file to its output folder.

settings -> resolve the log globs -> cache -> ``process_test(settings, logs)`` -> results
files, report with plots, review recording. The science is in the stages
(``hopperid.pipeline.stages.process_test``); this module only orchestrates.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from hopperid.errors import PipelineFileError
from hopperid.pipeline.cache import cache_key, load_cached, model_file, store_cached
from hopperid.pipeline.outputs import CACHE_DIR, check_out_dir, remove_leftovers, up_to_date, \
    write_output_set
from hopperid.pipeline.progress import SILENT, Progress
from hopperid.pipeline.results import TestResult, check_result, write_results
from hopperid.pipeline.settings import PipelineSettings, load_pipeline, resolve_logs

#: ``process_test(settings, logs) -> TestResult``: the stages of one test.
ProcessTest = Callable[[PipelineSettings, list[Path]], TestResult]


@dataclass(frozen=True)
class RunOutcome:
    """What one run produced.

    Attributes
    ----------
    result : TestResult
    out_dir : Path
    files : dict of str to Path
        ``document``, ``modes``, ``arrays``, ``model`` (when updated), ``report``,
        ``plot.<name>`` per PNG, ``review`` (when written).
    cache_hit : bool
        The result came from the cache.
    cache_key : str
    logs : tuple of Path
    warnings : tuple of str
        The result's warnings, then the pipeline's (review skipped, not cached, ...).
    """

    result: TestResult
    out_dir: Path
    files: dict[str, Path]
    cache_hit: bool
    cache_key: str
    logs: tuple[Path, ...]
    warnings: tuple[str, ...]


def _warn(notes: list[str], text: str) -> None:
    notes.append(text)
    warnings.warn(text, stacklevel=3)


def compute(settings: PipelineSettings, logs: Sequence[Path], process: ProcessTest | None,
            cache_dir: Path | None, progress: Progress = SILENT,
            notes: list[str] | None = None) -> tuple[TestResult, bool, str]:
    """The test's result, from the cache when ``cache_dir`` holds it; else from ``process``
    (None: the pipeline's stages, imported only then, so that a cache hit loads none).

    Returns
    -------
    result : TestResult
    cache_hit : bool
    key : str
        The cache key ("" when ``cache_dir`` is None: no caching).
    """
    key = ""
    if cache_dir is not None:
        with progress.step("hashing inputs"):
            key = cache_key(settings, logs)
        cached = load_cached(cache_dir, key)
        if cached is not None:
            progress.note(f"cache hit: {key[:12]}")
            return cached, True, key
    if process is None:
        from hopperid.pipeline.stages import process_test as process  # the stages: numpy, scipy
    with progress.step(f"processing {len(logs)} log(s)"):
        result = process(settings, list(logs))
    check_result(result)
    if cache_dir is not None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            store_cached(cache_dir, key, result)    # None: not cached, and the warning says why
        for w in caught:
            _warn([] if notes is None else notes, str(w.message))
    return result, False, key


def write_review_files(result: TestResult, out_dir: Path, notes: list[str]) -> dict[str, Path]:
    """Write ``review.rrd`` with ``hopperid.review.write_review`` and, beside it, the
    ``review-inputs.npz`` that ``hopperid review DIR`` reads; ``{}`` with a warning when
    they cannot be written (an optional output must not lose the results)."""
    from hopperid.review import INPUTS_FILE, save_inputs, write_review  # rerun only here

    if result.review_inputs is None:
        _warn(notes, "review.rrd not written: the result carries no review inputs")
        return {}
    try:
        rrd = out_dir / "review.rrd"
        write_review(result.review_inputs, rrd)
        inputs = save_inputs(result.review_inputs, out_dir / INPUTS_FILE)
    except Exception as exc:  # noqa: BLE001
        _warn(notes, f"review.rrd not written: {type(exc).__name__}: {exc}")
        return {}
    return {"review": rrd, "review_inputs": Path(inputs)}


def write_uff_file(result: TestResult, settings: PipelineSettings, out_dir: Path,
                   notes: list[str]) -> dict[str, Path]:
    """``{"uff": OUT/results.uff}``; ``{}`` with a warning when it cannot be written."""
    from hopperid.exchange.results import write_results_uff

    try:
        return {"uff": write_results_uff(result.document, result.arrays,
                                         settings.pipeline.setup, settings.pipeline.model,
                                         out_dir)}
    except Exception as exc:  # an optional output must not lose the results  # noqa: BLE001
        _warn(notes, f"results.uff not written: {type(exc).__name__}: {exc}")
        return {}


def write_outputs(result: TestResult, settings: PipelineSettings, out_dir: Path,
                  cache_hit: bool, progress: Progress = SILENT,
                  notes: list[str] | None = None, plots: bool = True) -> dict[str, Path]:
    """Write the results files, the report with its plots and (if enabled) review.rrd."""
    from hopperid.pipeline.report import write_report  # matplotlib only when reporting

    notes = [] if notes is None else notes
    with progress.step("writing results"):
        files = write_results(result, out_dir)
        files.update(write_uff_file(result, settings, out_dir, notes))
    with progress.step("writing report and plots" if plots else "writing report"):
        report, pngs = write_report(result, settings, out_dir, cache_hit=cache_hit, plots=plots)
    files["report"] = report
    files.update({f"plot.{p.stem}": p for p in pngs})
    if settings.review.enabled:
        with progress.step("writing review.rrd"):
            files.update(write_review_files(result, out_dir, notes))
    return files


def run_inputs(settings: PipelineSettings, logs: Sequence[Path]) -> list[Path]:
    """Every file a run reads: the pipeline, setup and model files and the logs."""
    return [p for p in (settings.path, settings.pipeline.setup, model_file(settings), *logs)
            if p is not None]


def run_test(settings: PipelineSettings, logs: Sequence[Path], out_dir: str | Path, *,
             process: ProcessTest | None = None, cache_dir: Path | None = None,
             progress: Progress = SILENT, plots: bool = True,
             force: bool = False) -> RunOutcome:
    """Process one test's ``logs`` and write everything into ``out_dir``.

    The outputs are written as one set (:mod:`hopperid.pipeline.outputs`): a killed run
    leaves the earlier set or a folder marked incomplete, never a mix that looks complete.

    Parameters
    ----------
    settings : PipelineSettings
    logs : sequence of Path
        One test's log files.
    out_dir : str or Path
        Empty, missing, or written by hopperid before (unless ``force``).
    process : callable, optional
        ``process_test(settings, logs) -> TestResult``; default
        :func:`hopperid.pipeline.stages.process_test`.
    cache_dir : Path, optional
        Where cached results live; None disables the cache.
    progress : Progress
    plots : bool
        Draw the PNG plots (False: report.md without them, much faster).
    force : bool
        Write into a non-empty folder that hopperid did not write, over same-named files.

    Raises
    ------
    OutputError
        ``out_dir`` is a file, holds files hopperid did not write (without ``force``), or an
        output would replace an input.
    """
    out = Path(out_dir)
    inputs = run_inputs(settings, logs)
    check_out_dir(out, inputs, force, "--out (pipeline.out)")
    notes: list[str] = []
    result, hit, key = compute(settings, logs, process, cache_dir, progress, notes)
    if out.is_dir():
        remove_leftovers(out)
    files = up_to_date(out, key, plots) if hit else None
    if files is not None and settings.review.enabled and "review" not in files:
        files = None
    if files is None:
        files = write_output_set(
            out, lambda stage: write_outputs(result, settings, stage, hit, progress, notes,
                                             plots), key, plots, inputs, force)
    else:
        progress.note(f"outputs in {out} are up to date")
    return RunOutcome(result, out, files, hit, key, tuple(logs),
                      (*result.warnings, *notes))


def output_dir(settings: PipelineSettings, out: str | Path | None) -> Path:
    """``out`` if given, else ``[pipeline] out``.

    Raises
    ------
    PipelineFileError
        Neither is given.
    """
    if out is not None:
        return Path(out)
    if settings.pipeline.out is None:
        raise PipelineFileError(f"{settings.path}: pipeline.out: missing and no --out given")
    return settings.pipeline.out


def run(pipeline_path: str | Path, out: str | Path | None = None, *, use_cache: bool = True,
        process: ProcessTest | None = None, progress: Progress = SILENT,
        plots: bool = True, force: bool = False) -> RunOutcome:
    """Run a pipeline file on its one test (``hopperid run PIPELINE``).

    Parameters
    ----------
    pipeline_path : str or Path
        The pipeline TOML file (docs/pipeline-file.md).
    out : str or Path, optional
        Output folder; default the file's ``[pipeline] out``.
    use_cache : bool
        Reuse a cached result keyed by the inputs' content (``OUT/.cache``).
    process : callable, optional
        ``process_test(settings, logs) -> TestResult``; default the pipeline stages.
    progress : Progress
        Step reporting (silent by default).
    plots : bool
        Draw the PNG plots of the report.
    force : bool
        Write into a non-empty folder that hopperid did not write (``--force``).

    Returns
    -------
    RunOutcome

    Raises
    ------
    PipelineFileError
        A malformed pipeline file, or a log glob that matches nothing.
    """
    settings = load_pipeline(pipeline_path)
    out_dir = output_dir(settings, out)
    logs = resolve_logs(settings)
    cache_dir = out_dir / CACHE_DIR if use_cache else None
    return run_test(settings, logs, out_dir, process=process, cache_dir=cache_dir,
                    progress=progress, plots=plots, force=force)
