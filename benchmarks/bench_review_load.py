"""Benchmark: how soon the review's first tab (the Overview: modal table and MAC values) is
drawn in headless Chromium (rerun web viewer, software rendering), for the bundled run's
recording against a recording holding the overview text only (the viewer's own start-up),
served as ``hopperid review --serve-web`` serves it (the viewer fetches the file) and as
``rerun FILE --serve-web`` does (rerun's server reads it, then spins a core).

Run: ``python benchmarks/bench_review_load.py [RESULT_DIR] [--rounds N]`` (default: runs
the bundled pipeline into a temporary folder; 3 rounds). Target: the recording opens (first
tab drawn) within 10 s. Needs .ci/install-browser. Seconds are wall time from serving the
file to the first screenshot that shows the tab (not rerun's welcome page); a screenshot
waits for the viewer's next frame, so the resolution is 1-2.5 s while it loads, and one
opening varies by up to +-2 s with the machine's load (printed). So the two recordings are
opened in alternation, ``N`` times each, and the medians and ranges are printed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.review import INPUTS_FILE, ReviewInputs, load_inputs, write_review  # noqa: E402
from tests.review.browser import missing, screenshot  # noqa: E402


def rgb(png: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def welcome(image: np.ndarray) -> bool:
    """rerun's welcome page (shown until the recording is): its blue "Welcome" source button."""
    box = image[66:84, 8:191]
    return int(((box[..., 2] > 180) & (box[..., 0] < 90)).sum()) > 1000


def text_drawn(png: Path) -> bool:
    """The Overview's text (top left), not the welcome page nor the dark page before it."""
    image = rgb(png)
    return image.mean() > 150 and not welcome(image) and int(np.all(image[120:400, :700] < 80, axis=-1).sum()) > 1500


def seconds_until(rrd: Path, until, out: Path, rerun_reads_file: bool = False) -> float:
    """Wall time [s] from serving ``rrd`` to the first screenshot for which ``until`` holds."""
    t0 = time.monotonic()
    stamps: list[float] = []

    def check(png: Path) -> bool:
        stamps.append(time.monotonic() - t0)
        return until(png)

    screenshot(rrd, out, wait_ms=200, until=check, timeout_s=240, interval_ms=300, rerun_reads_file=rerun_reads_file)
    return stamps[-1] if stamps and until(out) else float("nan")


def summary(seconds: list[float]) -> str:
    """``median 9.1 s (8.4-10.2 s, 3 openings)``."""
    return (f"median {np.median(seconds):.1f} s ({min(seconds):.1f}-{max(seconds):.1f} s, "
            f"{len(seconds)} openings)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", nargs="?", type=Path, help="a result folder of `hopperid run` (default: run one)")
    parser.add_argument("--rounds", type=int, default=3, help="openings of each recording (default 3)")
    args = parser.parse_args()
    if missing():
        sys.exit(f"bench_review_load: {missing()}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        result = args.result or d / "result"
        if args.result is None:
            subprocess.run([sys.executable, "-m", "hopperid", "run", str(ROOT / "pipelines" / "scaled_hopper.toml"),
                            "--out", str(result), "--no-plots", "--quiet"], check=True, cwd=ROOT,
                           stdout=subprocess.DEVNULL)
        inputs = load_inputs(result / INPUTS_FILE)
        full = write_review(inputs, d / "full.rrd")
        tiny = write_review(ReviewInputs(title=inputs.title, notes=inputs.notes), d / "tiny.rrd")
        ways = {"hopperid review --serve-web": False, "rerun FILE --serve-web": True}
        seconds: dict[tuple[str, str], list[float]] = {}
        loads = []
        for _ in range(args.rounds):
            for way, reads in ways.items():
                for name, rrd in (("tiny", tiny), ("full", full)):
                    seconds.setdefault((way, name), []).append(
                        seconds_until(rrd, text_drawn, d / f"{name}.png", rerun_reads_file=reads))
                    loads.append(os.getloadavg()[0])
        print(f"recording: {full.stat().st_size / 1e6:.1f} MB; load average {min(loads):.1f}-{max(loads):.1f}")
        for way in ways:
            tiny_s, full_s = seconds[(way, "tiny")], seconds[(way, "full")]
            print(f"served as {way}:")
            print(f"  overview text only (the viewer's start-up): {summary(tiny_s)}")
            print(f"  bundled run, first tab (modal table, MAC values): {summary(full_s)} (target < 10 s); "
                  f"ratio of medians {np.median(full_s) / np.median(tiny_s):.2f}")


if __name__ == "__main__":
    main()
