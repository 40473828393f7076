"""``hopperid run PIPELINE.toml [--out DIR] [--no-cache] [--json]`` and
``hopperid campaign PIPELINE.toml [--serial] [--scheduler ADDRESS] [--workers N]``
(also ``hopperid run --campaign``).

Progress goes to stderr; stdout carries the plain summary, or the JSON document with
``--json``. Exit codes: 0 success, 1 a campaign finished with failed tests, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
import warnings
from typing import TYPE_CHECKING, Any

from hopperid.formatting import format_uncertain, format_value, json_text, parameter_unit
from hopperid.pipeline.progress import SILENT, StderrProgress
from hopperid.pipeline.run import RunOutcome, run
from hopperid.options import number

if TYPE_CHECKING:  # campaigns load pandas and Dask: only `hopperid campaign` / `run --campaign`
    from hopperid.pipeline.campaign import CampaignOutcome


def _modes_lines(doc: dict[str, Any]) -> list[str]:
    lines = [f"identified modes ({len(doc.get('modes', []))}):"]
    for i, m in enumerate(doc.get("modes", []), start=1):
        paired = (f"MAC {format_value(m.get('mac'), decimals=3)} to initial model mode {m['model_mode']}"
                  if isinstance(m.get("model_mode"), int) else "not paired with a model mode")
        if isinstance(m.get("updated_model_mode"), int):
            paired += f" (updated model mode {m['updated_model_mode']})"
        lines.append(
            f"  mode {i}: f = {format_uncertain(m.get('frequency_hz'), m.get('frequency_std_hz'), 'Hz')}, "
            f"zeta = {format_uncertain(m.get('damping_ratio'), m.get('damping_ratio_std'))}, {paired}")
    return lines + [f"  harmonic {h['frequency_hz']:.4f} Hz (a line of the running machine, not "
                    f"a mode): {h.get('evidence', '')}" for h in doc.get("harmonics", [])]


def run_summary(outcome: RunOutcome) -> str:
    """The plain-text summary of one run."""
    doc = outcome.result.document
    lines = [f"{doc.get('pipeline', {}).get('name', '')}: results in {outcome.out_dir} "
             f"({'cache used' if outcome.cache_hit else 'computed; cache ' + ('stored' if outcome.cache_key else 'off')})"]
    lines += _modes_lines(doc)
    params = (doc.get("update") or {}).get("parameters", {})
    lines.append(f"updated parameters ({len(params)}):")
    lines += [f"  {k} = {format_uncertain(p.get('value'), p.get('std'), parameter_unit(k))} "
              f"(initial {format_value(p.get('initial'), parameter_unit(k))})"
              for k, p in params.items()]
    which = "updated" if (doc.get("model_modes") or {}).get("after") else "nominal"
    lines.append(f"resonance margins of the {which} model:")
    lines += [f"  {m.get('statement', '-')}" for m in doc.get("margins", [])]
    lines += [f"warning: {w}" for w in outcome.warnings]
    lines.append(f"verdict: {doc.get('verdict', '-')}")
    return "\n".join(lines)


def campaign_summary(outcome: CampaignOutcome) -> str:
    """The plain-text summary of a campaign."""
    n, failed = len(outcome.records), outcome.failed
    hits = sum(r.cache_hit for r in outcome.records)
    lines = [f"campaign: {n} tests on {outcome.mode} in {outcome.seconds:.1f} s, "
             f"{n - len(failed)} ok, {len(failed)} failed, {hits} from the cache"]
    lines += [f"  FAILED {r.name} ({', '.join(r.logs) or 'no logs'}): {r.error}" for r in failed]
    lines += [f"  {r.name}: {textwrap.shorten(str((r.document or {}).get('verdict', '-')), 100)}"
              for r in outcome.records if r.status == "ok"]
    flagged = [t for t in outcome.trends if t.flagged]
    lines.append(f"trends flagged: {len(flagged)}")
    lines += [f"  {t.statement}" for t in flagged]
    lines.append(f"table: {outcome.files['table']}; report: {outcome.files['report']}")
    return "\n".join(lines)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("pipeline", help="pipeline TOML file (docs/pipeline-file.md)")
    p.add_argument("--out", help="output folder (default: [pipeline] out)")
    p.add_argument("--no-cache", action="store_true", help="recompute, ignoring cached results")
    p.add_argument("--force", action="store_true", help="write into a non-empty output folder "
                   "that hopperid did not write, over same-named files")
    p.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--no-plots", action="store_true", help="report.md without the PNG plots")
    p.add_argument("--serial", action="store_true", help="campaign: run the tests in this process")
    p.add_argument("--scheduler", help="campaign: Dask scheduler address (default: local cluster)")
    p.add_argument("--workers", type=number(1, integer=True), help="campaign: local cluster workers")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``run`` and ``campaign``."""
    p = subparsers.add_parser("run", help="run a pipeline file on one test (or --campaign)",
                              description="Run a pipeline file (docs/pipeline-file.md) on its "
                              "test: ingest, FRFs, identification, update and margins; write "
                              "results.json, modes.csv, arrays.npz, the updated model, "
                              "report.md with its plots and review.rrd to the output folder.")
    _add_common(p)
    p.add_argument("--campaign", action="store_true", help="run the file's [campaign] on Dask")
    p.set_defaults(func=_main)
    c = subparsers.add_parser("campaign", help="run a pipeline file's [campaign] on Dask",
                              description="Run a pipeline file's [campaign]: every test folder "
                              "through the pipeline on Dask (or --serial), then the campaign "
                              "table, the trends across tests and campaign_report.md.")
    _add_common(c)
    c.set_defaults(func=_main, campaign=True)


def _emit_caught(caught: list[warnings.WarningMessage], known: tuple[str, ...]) -> None:
    for w in caught:
        if str(w.message) not in known:
            print(f"warning: {w.message}", file=sys.stderr)


def _main(args: argparse.Namespace) -> int:
    progress = SILENT if args.quiet else StderrProgress(prefix=f"hopperid {args.command}: ")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if args.campaign:
            from hopperid.pipeline.campaign import run_campaign

            outcome = run_campaign(args.pipeline, args.out, serial=args.serial,
                                   scheduler=args.scheduler, workers=args.workers,
                                   use_cache=not args.no_cache, progress=progress,
                                   plots=not args.no_plots)
            known = tuple(w for r in outcome.records for w in r.warnings)
        else:
            outcome = run(args.pipeline, args.out, use_cache=not args.no_cache, progress=progress,
                          plots=not args.no_plots, force=args.force)
            known = outcome.warnings
    _emit_caught(caught, known)
    if args.campaign:
        if args.json:
            print(json_text(json.loads(outcome.files["summary"].read_text())))
        else:
            print(campaign_summary(outcome))
        return 1 if outcome.failed else 0
    if args.json:
        print(json_text({"out_dir": outcome.out_dir, "cache_hit": outcome.cache_hit,
                         "files": outcome.files, "warnings": outcome.warnings,
                         "results": outcome.result.document}))
    else:
        print(run_summary(outcome))
    return 0
