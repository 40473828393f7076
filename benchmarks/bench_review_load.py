"""Benchmark: how soon the review's first tab (the Overview: modal table and MAC values) is
drawn in headless Chromium (rerun web viewer, software rendering), for the bundled run's
recording against a recording holding the overview text only (the viewer's own start-up).

Run: ``python benchmarks/bench_review_load.py [RESULT_DIR]`` (default: runs the bundled
pipeline into a temporary folder). Target: the recording opens (first tab drawn) within
10 s. Needs .ci/install-browser. Seconds are wall time from serving the file to the first
screenshot that shows the tab (not rerun's welcome page); a screenshot waits for the
viewer's next frame, so the resolution is a few seconds while it loads, and the machine's
load (printed) adds to both rows.
"""

from __future__ import annotations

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


def seconds_until(rrd: Path, until, out: Path) -> float:
    """Wall time [s] from serving ``rrd`` to the first screenshot for which ``until`` holds."""
    t0 = time.monotonic()
    stamps: list[float] = []

    def check(png: Path) -> bool:
        stamps.append(time.monotonic() - t0)
        return until(png)

    screenshot(rrd, out, wait_ms=1000, until=check, timeout_s=240, interval_ms=1500)
    return stamps[-1] if stamps and until(out) else float("nan")


def main() -> None:
    if missing():
        sys.exit(f"bench_review_load: {missing()}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        result = Path(sys.argv[1]) if len(sys.argv) > 1 else d / "result"
        if len(sys.argv) < 2:
            subprocess.run([sys.executable, "-m", "hopperid", "run", str(ROOT / "pipelines" / "scaled_hopper.toml"),
                            "--out", str(result), "--no-plots", "--quiet"], check=True, cwd=ROOT,
                           stdout=subprocess.DEVNULL)
        inputs = load_inputs(result / INPUTS_FILE)
        full = write_review(inputs, d / "full.rrd")
        tiny = write_review(ReviewInputs(title=inputs.title, notes=inputs.notes), d / "tiny.rrd")
        t_tiny = seconds_until(tiny, text_drawn, d / "tiny.png")
        t_full = seconds_until(full, text_drawn, d / "full.png")
        print(f"recording: {full.stat().st_size / 1e6:.1f} MB; load average {os.getloadavg()[0]:.1f}")
        print(f"overview text only: drawn after {t_tiny:.1f} s (the viewer's start-up)")
        print(f"bundled run: first tab (modal table, MAC values) drawn after {t_full:.1f} s (target < 10 s); "
              f"ratio {t_full / t_tiny:.2f}")


if __name__ == "__main__":
    main()
