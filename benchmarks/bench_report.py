"""Benchmark: draw the report's plots of the bundled main job, per figure (CPU seconds),
against drawing every channel of every test as its own full-size FRF figure (the obvious
alternative: one magnitude/phase/coherence figure per channel, 36 figures).

Run: ``python benchmarks/bench_report.py`` (target: all report plots in a few seconds; issue 27:
the serial total at most half that of pre-issue main 68d5d04, whose figures are drawn by the
same loop over ``hopperid.pipeline.report.plot_jobs(result, settings, out)`` in a worktree of
that commit, in alternating rounds in the same minutes; README "Benchmarks").
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from hopperid.figures import plots as figures
from hopperid.figures.report import frf_keys, make_plots, plot_jobs
from hopperid.pipeline.report import report_options
from hopperid.pipeline.run import run
from hopperid.pipeline.settings import load_pipeline

ROOT = Path(__file__).resolve().parents[1]


def cpu(fn) -> float:
    start = time.process_time()
    fn()
    return time.process_time() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        outcome = run(ROOT / "pipelines" / "scaled_hopper.toml", out, use_cache=False,
                      plots=False)    # (also writes review.rrd, not timed)
        result, settings = outcome.result, load_pipeline(ROOT / "pipelines" / "scaled_hopper.toml")
        plots: list[Path] = []
        ours = cpu(lambda: plots.extend(make_plots(result.document, result.arrays, report_options(settings), out)))
        # make_plots forks: its CPU above is the parent's only; each figure drawn here
        # serially, in this process, gives every figure's own cost
        serial = []
        for _, draw in plot_jobs(result.document, result.arrays, report_options(settings), out):
            drawn: list[Path | None] = []
            serial.append((cpu(lambda: drawn.append(draw())), drawn[0].name if drawn[0] else "-"))
        print("each figure drawn serially [s CPU]: "
              + ", ".join(f"{name} {t:.2f}" for t, name in serial)
              + f"; total {sum(t for t, _ in serial):.2f}")
        info = {str(f["key"]): f for f in result.document["frfs"]}

        def every_channel() -> None:
            for k in frf_keys(result.arrays):
                for c in range(result.arrays[f"frf.{k}.H"].shape[0]):
                    figures.plot_frf(result.arrays, k, {**info[k], "channels": None},
                                     out / f"one_{k}_{c}.png", driving=[c])

        alternative = cpu(every_channel)
    print(f"report plots: {len(plots)} figures in {ours:.2f} s CPU "
          f"({', '.join(p.name for p in plots)})")
    print(f"one full FRF figure per channel: {alternative:.2f} s CPU "
          f"(x{alternative / ours:.1f} the report's)")


if __name__ == "__main__":
    main()
