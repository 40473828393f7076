"""report.md of a run's test and campaign_report.md of a campaign: the pipeline file's
settings handed to :mod:`hopperid.figures.report`, which writes them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hopperid.figures.report import ReportOptions
from hopperid.figures import report as _report
from hopperid.pipeline.results import TestResult
from hopperid.pipeline.settings import PipelineSettings


def report_options(settings: PipelineSettings) -> ReportOptions:
    """What the report needs of the pipeline file."""
    return ReportOptions(settings.pipeline.name, settings.path, settings.pipeline.setup,
                         settings.pipeline.model, settings.margins.band_hz,
                         settings.margins.required_ratio, settings.report.log_frequency,
                         settings.report.all_channels)


def write_report(result: TestResult, settings: PipelineSettings, out_dir: str | Path, *,
                 cache_hit: bool = False, plots: bool = True) -> tuple[Path, list[Path]]:
    """Draw the plots (if ``plots``) and write report.md of ``result`` into ``out_dir``;
    return (report, PNGs)."""
    return _report.write_report(result.document, result.arrays, result.warnings,
                                report_options(settings), out_dir, cache_hit=cache_hit,
                                plots=plots)


def write_campaign_report(settings: PipelineSettings, records: Any, table: Any, trends: Any,
                          out_dir: str | Path) -> tuple[Path, list[Path]]:
    """campaign_report.md with the tests, failures, flagged trends and trend plots."""
    return _report.write_campaign_report(settings.pipeline.name, settings.margins.required_ratio,
                                         records, table, trends, out_dir)
