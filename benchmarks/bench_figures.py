"""Benchmark: the report's 8 figures of the bundled main job drawn one after the other in
this process, a few rounds after one pipeline run (CPU seconds per figure and per round).

The baseline is the same loop on an older checkout: the script also runs on the layout
before ``hopperid.figures.report`` (``hopperid.pipeline.report.plot_jobs(result, settings,
out)``, e.g. pre-issue-27 main 68d5d04), so that both are timed by one loop, e.g.
``cd CHECKOUT && PYTHONPATH=$PWD python /path/to/benchmarks/bench_figures.py``, alternating
runs in the same minutes.

Run: ``python benchmarks/bench_figures.py [--rounds 3]`` from the checkout to time.
"""

from __future__ import annotations

import argparse
import gc
import tempfile
import time
from pathlib import Path

from hopperid.pipeline.run import run
from hopperid.pipeline.settings import load_pipeline

ROOT = Path.cwd()
PIPELINE = ROOT / "pipelines" / "scaled_hopper.toml"


def jobs_of(result, settings, out: Path):
    """The checkout's figure jobs, ``[(cost, draw)]``, in either layout."""
    try:
        from hopperid.figures.report import plot_jobs
        from hopperid.pipeline.report import report_options
    except ImportError:            # before hopperid.figures.report
        from hopperid.pipeline.report import plot_jobs

        return plot_jobs(result, settings, out)
    return plot_jobs(result.document, result.arrays, report_options(settings), out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    rounds = parser.parse_args().rounds
    out = Path(tempfile.mkdtemp())
    result = run(PIPELINE, out, use_cache=False, plots=False).result
    settings = load_pipeline(PIPELINE)
    for k in range(rounds):
        gc.collect()
        costs = []
        for _, draw in jobs_of(result, settings, out):
            start = time.process_time()
            path = draw()
            costs.append((path.name if path else "-", time.process_time() - start))
        print(f"round {k}: {sum(t for _, t in costs):.2f} s CPU: "
              + ", ".join(f"{name} {t:.2f}" for name, t in costs), flush=True)


if __name__ == "__main__":
    main()
