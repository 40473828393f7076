"""Open a recording in the rerun web viewer in headless chromium and screenshot it.

Needs Debian's chromium and playwright-core (``.ci/install-browser``); outside hosts are
blocked by the page script. The rerun server runs in its own process group, killed after.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.parse
from collections.abc import Callable
from pathlib import Path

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


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_port(port: int, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"rerun web viewer did not listen on port {port}")


def screenshot(rrd: Path, out: Path, wait_ms: int = 8000, size: tuple[int, int] = (1600, 1000),
               until: Callable[[Path], bool] | None = None, timeout_s: float = 90.0) -> Path:
    """Serve ``rrd`` with ``rerun --serve-web`` and save a headless-chromium screenshot.

    With ``until``, screenshots are taken every 3 s after ``wait_ms`` and the first one for
    which ``until(png)`` holds is returned (the last one if none does within ``timeout_s``).
    """
    subprocess.run(["rerun", "analytics", "disable"], capture_output=True, check=False)
    web, grpc = free_port(), free_port()
    server = subprocess.Popen(
        ["rerun", str(rrd), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_port(web, 30)
        _wait_port(grpc, 30)
        proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        count = 1 if until is None else max(1, int((timeout_s - wait_ms / 1000) / 3))
        with tempfile.TemporaryDirectory() as profile:
            env = {**os.environ, "HOPPERID_PLAYWRIGHT_DIR": str(playwright_dir()), "HOPPERID_CHROMIUM_PROFILE": profile}
            node = subprocess.Popen(["node", str(SCRIPT), f"http://127.0.0.1:{web}/?url={proxy}", str(out), str(wait_ms),
                                     str(size[0]), str(size[1]), str(count), "3000"], env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            try:
                return _collect(node, out, count, until, timeout_s + 30)
            finally:
                if node.poll() is None:
                    os.killpg(node.pid, signal.SIGTERM)
                node.wait(timeout=10)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)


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
