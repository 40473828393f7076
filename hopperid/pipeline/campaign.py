"""``hopperid.run_campaign``: the same pipeline over many tests, in parallel on Dask.

Each test runs :func:`hopperid.pipeline.run.run_test` into ``OUT/tests/<name>/`` on a
worker (outputs are written by the workers: with a remote scheduler, logs and ``OUT``
must be on a file system the workers share). A test that fails (a broken log) is recorded
with its error; the others complete. The results table (``OUT/campaign.parquet``, long
format, see docs/pipeline-file.md), ``OUT/campaign.json`` (tests and trends) and
``OUT/campaign_report.md`` are written by the client. ``serial=True`` runs the same
function in-process, in order; the results are the same.
"""

from __future__ import annotations

import json
import logging
import time
import traceback
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hopperid.errors import PipelineFileError
from hopperid.pipeline.progress import SILENT, Progress
from hopperid.formatting import jsonable
from hopperid.pipeline.results import MODE_COLUMNS
from hopperid.pipeline.outputs import CACHE_DIR
from hopperid.pipeline.run import ProcessTest, output_dir, run_test
from hopperid.pipeline.settings import PipelineSettings, expand, load_pipeline
from hopperid.experiment.trends import Trend, find_trends

TABLE_COLUMNS = ("test", "order", "status", "error", "kind", "item", "quantity", "value", "text")


@dataclass(frozen=True)
class TestSpec:
    """One test of a campaign: its name, position in test order and log patterns/files."""

    __test__ = False

    name: str
    order: int
    logs: tuple[Path, ...]
    error: str = ""


@dataclass(frozen=True)
class TestRecord:
    """What one campaign test produced (``document`` is None when it failed)."""

    __test__ = False

    name: str
    order: int
    logs: tuple[str, ...]
    status: str
    error: str
    out_dir: str
    cache_hit: bool
    seconds: float
    document: dict[str, Any] | None
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class CampaignOutcome:
    """A whole campaign: per-test records (in test order), the table, the trends, files."""

    records: tuple[TestRecord, ...]
    table: pd.DataFrame
    trends: tuple[Trend, ...]
    files: dict[str, Path]
    mode: str
    seconds: float

    @property
    def failed(self) -> tuple[TestRecord, ...]:
        """The tests that failed."""
        return tuple(r for r in self.records if r.status != "ok")


def _folder_test(settings: PipelineSettings, folder: Path, order: int) -> TestSpec:
    logs: list[Path] = []
    try:
        for pattern in settings.campaign.logs:
            logs += [p for p in expand(str(folder / pattern), settings.path,
                                       "campaign.logs glob") if p not in logs]
    except PipelineFileError as exc:
        return TestSpec(folder.name, order, (), str(exc))
    return TestSpec(folder.name, order, tuple(logs))


def resolve_tests(settings: PipelineSettings) -> list[TestSpec]:
    """The campaign's tests in test order (sorted folder names, then listed order).

    A folder without matching logs becomes a test that fails with that error; a
    ``tests`` glob matching no folder at all raises.

    Raises
    ------
    PipelineFileError
        No ``[campaign]`` section, or a ``tests`` glob that matches nothing.
    """
    if settings.campaign is None:
        raise PipelineFileError(f"{settings.path}: campaign: no [campaign] section")
    specs: list[TestSpec] = []
    for spec in settings.campaign.tests:
        if spec[0] == "dir:":
            folders = [p for p in expand(spec[1], settings.path, "campaign.tests glob") if p.is_dir()]
            if not folders:
                raise PipelineFileError(f"{settings.path}: campaign.tests glob {spec[1]!r} "
                                        "matches no folder")
            specs += [_folder_test(settings, f, len(specs) + i) for i, f in enumerate(folders)]
            continue
        logs: list[Path] = []
        for pattern in spec:
            logs += [p for p in expand(pattern, settings.path, "campaign.tests glob") if p not in logs]
        specs.append(TestSpec(logs[0].parent.name, len(specs), tuple(logs)))
    return _unique_names(specs)


def _unique_names(specs: list[TestSpec]) -> list[TestSpec]:
    seen: dict[str, int] = {}
    out = []
    for s in specs:
        seen[s.name] = seen.get(s.name, 0) + 1
        name = s.name if seen[s.name] == 1 else f"{s.name}-{seen[s.name]}"
        out.append(TestSpec(name, s.order, s.logs, s.error))
    return out


def process_one(settings: PipelineSettings, spec: TestSpec, out_root: Path,
                cache_dir: Path | None, process: ProcessTest | None,
                plots: bool = True) -> TestRecord:
    """Run one campaign test; any exception becomes a failed :class:`TestRecord`."""
    start = time.perf_counter()
    out = out_root / "tests" / spec.name
    logs = tuple(str(p) for p in spec.logs)
    if spec.error:
        return TestRecord(spec.name, spec.order, logs, "failed", spec.error, str(out), False,
                          0.0, None)
    try:
        outcome = run_test(settings, spec.logs, out, process=process, cache_dir=cache_dir,
                           plots=plots)
    except Exception as exc:  # one broken test must not stop the campaign  # noqa: BLE001
        error = f"{type(exc).__name__}: {exc}"
        tb = traceback.format_exc(limit=-3)
        return TestRecord(spec.name, spec.order, logs, "failed", error, str(out), False,
                          time.perf_counter() - start, None, (tb,))
    return TestRecord(spec.name, spec.order, logs, "ok", "", str(out), outcome.cache_hit,
                      time.perf_counter() - start, jsonable(outcome.result.document),
                      outcome.warnings)


def _run_serial(args: tuple, specs: Sequence[TestSpec], progress: Progress) -> list[TestRecord]:
    records = []
    for i, spec in enumerate(specs, start=1):
        records.append(process_one(args[0], spec, *args[1:]))
        progress.count(i, len(specs), f"{spec.name}: {records[-1].status}")
    return records


def _dask_client(scheduler: str, workers: int):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _run_dask(args: tuple, specs: Sequence[TestSpec], scheduler: str, workers: int,
              progress: Progress) -> list[TestRecord]:
    from dask.distributed import as_completed

    client, cluster = _dask_client(scheduler, workers)
    try:
        futures = client.map(process_one, [args[0]] * len(specs), specs, *[[a] * len(specs) for a in args[1:]],
                             pure=False)
        index = {f.key: s for f, s in zip(futures, specs)}
        done: dict[str, TestRecord] = {}
        for i, fut in enumerate(as_completed(futures), start=1):
            spec = index[fut.key]
            done[spec.name] = (fut.result() if fut.status == "finished" else
                               TestRecord(spec.name, spec.order, tuple(map(str, spec.logs)),
                                          "failed", f"worker error: {fut.exception()!r}", "",
                                          False, 0.0, None))
            progress.count(i, len(specs), f"{spec.name}: {done[spec.name].status}")
        return [done[s.name] for s in specs]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_campaign(pipeline_path: str | Path, out: str | Path | None = None, *,
                 serial: bool = False, scheduler: str | None = None, workers: int | None = None,
                 use_cache: bool = True, process: ProcessTest | None = None,
                 progress: Progress = SILENT, plots: bool = True) -> CampaignOutcome:
    """Run a pipeline file's ``[campaign]`` (``hopperid run --campaign PIPELINE``).

    Parameters
    ----------
    pipeline_path : str or Path
    out : str or Path, optional
        Output folder; default ``[pipeline] out``.
    serial : bool
        Run in this process, in test order, without Dask.
    scheduler : str, optional
        A Dask scheduler address; default ``[campaign] scheduler`` ("" = a local cluster).
    workers : int, optional
        Local cluster workers (one thread each, separate processes); default
        ``[campaign] workers``.
    use_cache : bool
        Reuse cached test results (``OUT/.cache``, shared by the tests).
    process : callable, optional
        ``process_test(settings, logs) -> TestResult``, importable by the workers.
    progress : Progress
    plots : bool
        Draw each test's PNG plots (the campaign's trend plots are always drawn).

    Returns
    -------
    CampaignOutcome

    Notes
    -----
    A local cluster starts worker processes by spawning: call this from under
    ``if __name__ == "__main__":`` in a script.
    """
    start = time.perf_counter()
    settings = load_pipeline(pipeline_path)
    out_dir = output_dir(settings, out)
    specs = resolve_tests(settings)
    cache_dir = out_dir / CACHE_DIR if use_cache else None
    args = (settings, out_dir, cache_dir, process, plots)
    camp = settings.campaign
    if serial:
        records, mode = _run_serial(args, specs, progress), "serial"
    else:
        address = camp.scheduler if scheduler is None else scheduler
        n = workers or camp.workers
        mode = f"dask {address}" if address else f"dask local cluster, {n} workers"
        with progress.step(f"campaign of {len(specs)} tests on {mode}"):
            records = _run_dask(args, specs, address, n, progress)
    return finish_campaign(settings, records, out_dir, mode, time.perf_counter() - start)


def finish_campaign(settings: PipelineSettings, records: Sequence[TestRecord], out_dir: Path,
                    mode: str, seconds: float) -> CampaignOutcome:
    """Build the table and trends of finished tests and write the campaign files."""
    from hopperid.pipeline.report import write_campaign_report

    table = campaign_table(records)
    trends = tuple(find_trends(table, required_ratio=settings.margins.required_ratio))
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"table": out_dir / "campaign.parquet", "summary": out_dir / "campaign.json"}
    table.to_parquet(files["table"], index=False)
    files["summary"].write_text(json.dumps(campaign_document(settings, records, trends, mode),
                                           indent=2, allow_nan=False) + "\n", encoding="utf-8")
    report, plots = write_campaign_report(settings, records, table, trends, out_dir)
    files["report"] = report
    files.update({f"plot.{p.stem}": p for p in plots})
    return CampaignOutcome(tuple(records), table, trends, files, mode, seconds)


def campaign_document(settings: PipelineSettings, records: Sequence[TestRecord],
                      trends: Sequence[Trend], mode: str) -> dict[str, Any]:
    """The campaign.json document: tests (status, error, verdict) and trends."""
    tests = [{"name": r.name, "order": r.order, "logs": list(r.logs), "status": r.status,
              "error": r.error, "out_dir": r.out_dir, "cache_hit": r.cache_hit,
              "seconds": r.seconds, "verdict": (r.document or {}).get("verdict")}
             for r in records]
    return jsonable({"pipeline": {"name": settings.pipeline.name, "file": str(settings.path)},
                     "mode": mode, "tests": tests,
                     "failed": [t["name"] for t in tests if t["status"] != "ok"],
                     "trends": [asdict(t) for t in trends]})


def _rows(doc: dict[str, Any]) -> list[tuple[str, str, str, float]]:
    rows = []
    for i, m in enumerate(doc.get("modes", []), start=1):
        paired = isinstance(m.get("model_mode"), int)      # model mode number, from 1
        item = f"mode{m['model_mode']}" if paired else f"unpaired{i}"
        rows += [("mode", item, q, m.get(q)) for q in MODE_COLUMNS if not q.endswith("model_mode")]
    for name, p in (doc.get("update") or {}).get("parameters", {}).items():
        rows += [("parameter", name, q, p.get(q)) for q in ("value", "std", "initial")]
    err = (doc.get("update") or {}).get("frf_error_db", {})
    for q in (q for q in ("before", "after") if q in err):
        value = err[q]
        parts = value if isinstance(value, dict) else {"all": value}   # per FRF and "all"
        rows += [("update", "frf_error_db" if k == "all" else f"frf_error_db:{k}", q, v)
                 for k, v in parts.items()]
    for k, m in enumerate(doc.get("model_modes", {}).get("after", []), start=1):
        rows += [("model_mode", f"mode{k}", q, m.get(q)) for q in ("frequency_hz", "damping_ratio")]
    for k, m in enumerate(doc.get("margins", []), start=1):
        rows += [("margin", f"mode{k}", q, m.get(q))
                 for q in ("frequency_hz", "margin_hz", "margin_ratio", "clear")]
    return rows


def _number(value: Any) -> float:
    """A table value: numbers and booleans as float, anything else (None, text) as NaN."""
    return float(value) if isinstance(value, (int, float, np.number, np.bool_)) else np.nan


def campaign_table(records: Sequence[TestRecord]) -> pd.DataFrame:
    """The long results table: one row per (test, kind, item, quantity).

    ``kind`` is ``test`` (one row per test: ``quantity="n_modes"``, the verdict in
    ``text``), ``mode``, ``parameter``, ``update``, ``model_mode`` or ``margin``; a failed
    test has only its ``test`` row, with ``status="failed"`` and the ``error``.
    """
    rows = []
    for r in records:
        doc = r.document or {}
        head = (r.name, r.order, r.status, r.error)
        rows.append((*head, "test", "", "n_modes",
                     float(len(doc.get("modes", []))) if r.document else np.nan,
                     str(doc.get("verdict", ""))))
        rows += [(*head, k, i, q, _number(v), "") for k, i, q, v in _rows(doc)]
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    return table.astype({"order": "int64", "value": "float64"})
