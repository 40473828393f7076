"""``hopperid review RESULT_DIR|LOG... [--save OUT.rrd] [--spawn] [--serve-web]``."""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from hopperid.errors import PipelineFileError
from hopperid.ingest import read_log
from hopperid.review.build import recording_traces
from hopperid.review.inputs import ReviewInputs
from hopperid.review.write import write_review


def review_result_dir(path: Path) -> ReviewInputs:
    """The review of a pipeline result folder: the review inputs of the run that wrote it.

    ``hopperid run`` records the cache key of the files it wrote (``.outputs.json``) and
    keeps the whole result, review inputs included, in ``.cache/<key>.pkl``.

    Raises
    ------
    PipelineFileError
        The folder holds no pipeline result, or its cached result is gone.
    """
    import json

    from hopperid.pipeline.cache import load_cached
    from hopperid.pipeline.run import CACHE_DIR, OUTPUTS_MARKER

    marker = path / OUTPUTS_MARKER
    if not marker.is_file():
        raise PipelineFileError(f"{path}: no pipeline result here (no {OUTPUTS_MARKER}); run "
                                "`hopperid run PIPELINE.toml --out DIR` first, or pass log files")
    key = json.loads(marker.read_text(encoding="utf-8")).get("key", "")
    result = load_cached(path / CACHE_DIR, key) if key else None
    if result is None or result.review_inputs is None:
        raise PipelineFileError(f"{path}: the result's review inputs are not cached "
                                f"({CACHE_DIR}/{key or '?'}.pkl); re-run the pipeline")
    return result.review_inputs


def review_logs(paths: list[Path]) -> ReviewInputs:
    """The review of raw logs only: every stream, its gaps and clipped samples."""
    traces = tuple(t for p in paths for t in recording_traces(read_log(p), log=p.stem))
    notes = "Raw logs: " + ", ".join(str(p) for p in paths)
    return ReviewInputs(title="hopperid review: raw logs", streams=traces, notes=notes)


def run_review(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.paths]
    inputs = review_result_dir(paths[0]) if len(paths) == 1 and paths[0].is_dir() else review_logs(paths)
    out = Path(args.save) if args.save else Path(paths[0]).with_suffix(".rrd") if not paths[0].is_dir() \
        else paths[0] / "review.rrd"
    write_review(inputs, out)
    print(f"wrote {out}")
    if args.spawn or args.serve_web:
        extra = ["--serve-web", "--bind", "127.0.0.1"] if args.serve_web else []
        return subprocess.call(["rerun", str(out), *extra])
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``review``."""
    p = subparsers.add_parser("review", help="write a rerun recording reviewing a result folder or raw logs",
                              description=__doc__)
    p.add_argument("paths", nargs="+", metavar="RESULT_DIR|LOG", help="a pipeline result folder, or log files")
    p.add_argument("--save", metavar="OUT.rrd", help="output file (default: next to the input)")
    p.add_argument("--spawn", action="store_true", help="open the recording in the rerun viewer")
    p.add_argument("--serve-web", action="store_true", help="serve the recording to a web viewer on 127.0.0.1")
    p.set_defaults(func=run_review)
