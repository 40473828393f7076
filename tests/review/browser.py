"""Open a recording in the rerun web viewer in headless chromium and screenshot it.

Needs Debian's chromium and playwright-core (``.ci/install-browser``); outside hosts are
blocked by the page script. The rerun server runs in its own process group, killed after.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from hopperid.review.serve import serving, stop_group

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "screenshot.mjs"
CI_DIR = HERE.parents[1] / ".ci"


def playwright_dir() -> Path | None:
    """Folder whose ``node_modules`` holds playwright-core, or None."""
    for d in (os.environ.get("HOPPERID_PLAYWRIGHT_DIR"), str(CI_DIR)):
        if d and (Path(d) / "node_modules" / "playwright-core").is_dir():
            return Path(d)
    return None


def missing() -> str:
    """Why the browser test cannot run here ('' when it can)."""
    if not Path(os.environ.get("HOPPERID_CHROMIUM", "/usr/bin/chromium")).exists():
        return "Debian chromium not installed (run .ci/install-browser)"
    if shutil.which("node") is None:
        return "node not installed"
    if playwright_dir() is None:
        return "playwright-core not installed in .ci/node_modules (run .ci/install-browser)"
    if shutil.which("rerun") is None:
        return "rerun CLI not on PATH"
    return ""


def screenshot(rrd: Path, out: Path, wait_ms: int = 8000, size: tuple[int, int] = (1600, 1000),
               until: Callable[[Path], bool] | None = None, timeout_s: float = 90.0,
               count: int | None = None, interval_ms: int = 3000, rerun_reads_file: bool = False) -> Path:
    """Serve ``rrd`` (:func:`hopperid.review.serve.serving`) and save a headless-chromium
    screenshot.

    With ``until``, screenshots are taken every ``interval_ms`` after ``wait_ms`` and the
    first one for which ``until(png)`` holds is returned (the last one if none does within
    ``timeout_s``). With ``count`` (no ``until``), ``count`` shots ``out-<k>.png`` are kept.
    With ``rerun_reads_file`` the rerun server reads ``rrd`` itself, as ``rerun FILE
    --serve-web`` does.
    """
    for stale in out.parent.glob(f"{out.stem}-*.png"):   # shots of an earlier run are not this one's
        if stale.stem.rsplit("-", 1)[1].isdigit() and stale.stem.rsplit("-", 1)[0] == out.stem:
            stale.unlink()
    with serving(rrd, rerun_reads_file=rerun_reads_file) as (url, _):
        shots = count or (1 if until is None else max(1, int((timeout_s - wait_ms / 1000) / (interval_ms / 1000))))
        with tempfile.TemporaryDirectory() as profile:
            env = {**os.environ, "HOPPERID_PLAYWRIGHT_DIR": str(playwright_dir()), "HOPPERID_CHROMIUM_PROFILE": profile}
            node = subprocess.Popen(["node", str(SCRIPT), url, str(out), str(wait_ms), str(size[0]), str(size[1]),
                                     str(shots), str(interval_ms)], env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                if count:
                    node.wait(timeout=timeout_s + 30)
                    return out
                return _collect(node, out, shots, until, timeout_s + 30)
            finally:
                stop_group(node)


def _collect(node: subprocess.Popen, out: Path, count: int, until: Callable[[Path], bool] | None,
             timeout_s: float) -> Path:
    """Wait for the node script's screenshots; the first passing ``until`` (or the last)."""
    if until is None:
        node.wait(timeout=timeout_s)
        return out
    end, last = time.monotonic() + timeout_s, out
    for k in range(count):
        shot = out.with_name(f"{out.stem}-{k}.png")
        while not shot.exists() and node.poll() is None and time.monotonic() < end:
            time.sleep(0.3)
        if not shot.exists():
            break
        last = shot
        if until(shot):
            break
    shutil.copyfile(last, out)
    return out
