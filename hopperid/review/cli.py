"""``hopperid review RESULT_DIR|LOG... [--save OUT.rrd] [--force] [--spawn] [--serve-web]``.

A result folder is reviewed from its files alone (``review-inputs.npz``, written by
``hopperid run``): no pipeline cache is read and nothing of :mod:`hopperid.pipeline` is
imported. The recording goes to a new file (``review-1.rrd``, ``review-2.rrd``, ...) so the
``review.rrd`` the run wrote is never overwritten.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from pathlib import Path

from hopperid.errors import PipelineFileError
from hopperid.ingest import read_log
from hopperid.review.build import recording_traces
from hopperid.review.inputs import ReviewInputs
from hopperid.review.serve import serving
from hopperid.review.store import INPUTS_FILE, load_inputs
from hopperid.review.write import write_review


#: The marker a pipeline run keeps in its output folder (``pipeline.outputs.OUTPUTS_MARKER``;
#: review comes before pipeline in the layers, so it names the file itself).
OUTPUTS_MARKER = ".outputs.json"


def review_result_dir(path: Path) -> ReviewInputs:
    """The review inputs a pipeline run saved in result folder ``path``.

    Raises
    ------
    PipelineFileError
        The folder holds no ``review-inputs.npz``, or its marker says the run's files are
        not one complete set (being moved, or one missing).
    """
    file = path / INPUTS_FILE
    if not file.is_file():
        hint = ("the run had [review] enabled = false, or predates this file; re-run it"
                if (path / "results.json").is_file() else "run `hopperid run PIPELINE.toml --out DIR` first")
        raise PipelineFileError(f"{path}: no {INPUTS_FILE} here ({hint}), or pass log files")
    check_one_set(path)
    return load_inputs(file)


def check_one_set(path: Path) -> None:
    """Refuse a result folder whose marker is not ``complete`` (a run stopped while moving
    its files: results.json of one run, review-inputs.npz of another) or whose files no
    lacks a file it lists. A folder without a marker is taken as it is."""
    import json

    try:
        marker = json.loads((path / OUTPUTS_MARKER).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return
    except (OSError, ValueError) as exc:
        raise PipelineFileError(f"{path}: {OUTPUTS_MARKER} cannot be read ({exc}): re-run "
                                "`hopperid run` into this folder") from None
    if not isinstance(marker, dict) or marker.get("state") != "complete":
        state = marker.get("state") if isinstance(marker, dict) else marker
        raise PipelineFileError(f"{path}: the run's files are not one complete set (marker "
                                f"state {state!r}: a run stopped while moving them); re-run "
                                "`hopperid run` into this folder")
    missing = [rel for rel in marker.get("files", {}).values() if not (path / rel).is_file()]
    if missing:
        raise PipelineFileError(f"{path}: {', '.join(missing)} of the run's set missing; "
                                "re-run `hopperid run` into this folder")


def review_logs(paths: list[Path]) -> ReviewInputs:
    """The review of raw logs only: every stream, its gaps and clipped samples."""
    traces = tuple(t for p in paths for t in recording_traces(read_log(p), log=p.stem))
    notes = "Raw logs: " + ", ".join(str(p) for p in paths)
    return ReviewInputs(title="hopperid review: raw logs", streams=traces, notes=notes)


def new_file(folder: Path, stem: str) -> Path:
    """``folder/<stem>-<n>.rrd`` for the smallest n >= 1 not taken."""
    n = 1
    while (folder / f"{stem}-{n}.rrd").exists():
        n += 1
    return folder / f"{stem}-{n}.rrd"


def output_path(paths: list[Path], save: str | None, force: bool) -> Path:
    """Where the recording goes: ``--save`` (refused if it exists, unless ``--force``), else
    a new file next to the input."""
    if save:
        out = Path(save)
        if out.exists() and not force:
            raise PipelineFileError(f"--save {out}: the file exists; pass --force to replace it")
        if out.resolve() in {p.resolve() for p in paths}:
            raise PipelineFileError(f"--save {out}: that is an input")
        return out
    first = paths[0]
    return new_file(first, "review") if first.is_dir() else new_file(first.parent, first.stem)


def serve(out: Path) -> int:
    """Serve ``out`` to the web viewer until interrupted; print its URL on one line."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, interrupt)   # so that the server's group is ended on these too
    with serving(out) as (url, server):
        print(url, flush=True)
        try:
            return server.wait()
        except KeyboardInterrupt:
            return 0


def run_review(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.paths]
    if len(paths) > 1 and any(p.is_dir() for p in paths):
        raise PipelineFileError("review: give one result folder, or log files")
    inputs = review_result_dir(paths[0]) if paths[0].is_dir() else review_logs(paths)
    out = output_path(paths, args.save, args.force)
    write_review(inputs, out)
    print(f"wrote {out}", file=sys.stderr if args.serve_web else sys.stdout)
    if args.serve_web:
        return serve(out)
    if args.spawn:
        return subprocess.call(["rerun", str(out)])
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``review``."""
    p = subparsers.add_parser("review", help="write a rerun recording reviewing a result folder or raw logs",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("paths", nargs="+", metavar="RESULT_DIR|LOG", help="a pipeline result folder, or log files")
    p.add_argument("--save", metavar="OUT.rrd",
                   help="output file (default: a new review-<n>.rrd in the folder, or <log>-<n>.rrd)")
    p.add_argument("--force", action="store_true", help="replace an existing --save file")
    p.add_argument("--spawn", action="store_true", help="open the recording in the native rerun viewer")
    p.add_argument("--serve-web", action="store_true",
                   help="serve the recording to a web viewer on 127.0.0.1; prints its URL on one line, "
                        "Ctrl-C ends the server")
    p.set_defaults(func=run_review)
