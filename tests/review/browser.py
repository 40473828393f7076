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


def screenshot(rrd: Path, out: Path, wait_ms: int = 8000, size: tuple[int, int] = (1600, 1000)) -> Path:
    """Serve ``rrd`` with ``rerun --serve-web`` and save a headless-chromium screenshot."""
    subprocess.run(["rerun", "analytics", "disable"], capture_output=True, check=False)
    web, grpc = free_port(), free_port()
    server = subprocess.Popen(
        ["rerun", str(rrd), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_port(web, 30)
        _wait_port(grpc, 30)
        proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        with tempfile.TemporaryDirectory() as profile:
            env = {**os.environ, "HOPPERID_PLAYWRIGHT_DIR": str(playwright_dir()), "HOPPERID_CHROMIUM_PROFILE": profile}
            subprocess.run(["node", str(SCRIPT), f"http://127.0.0.1:{web}/?url={proxy}", str(out), str(wait_ms),
                            str(size[0]), str(size[1])], env=env, check=True, timeout=120, capture_output=True)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)
    return out
