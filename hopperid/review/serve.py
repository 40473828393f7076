"""Serve a recording to the rerun web viewer: ``rerun FILE --serve-web`` as a child process
group on 127.0.0.1, its viewer URL, and an end to the group on exit."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import tempfile
import time
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

from hopperid.errors import PipelineFileError


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def viewer_url(web_port: int, grpc_port: int) -> str:
    """The web viewer's URL that opens the recording the server on ``grpc_port`` holds."""
    proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    return f"http://127.0.0.1:{web_port}/?url={proxy}"


def _wait_port(port: int, server: subprocess.Popen, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and server.poll() is None:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise PipelineFileError(f"rerun --serve-web did not listen on port {port} "
                            f"(exit code {server.poll()}); is the rerun CLI installed?")


def stop_group(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """End ``process`` and every process of its group (SIGTERM, then SIGKILL)."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=timeout_s)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)   # children left after the leader exited


@contextlib.contextmanager
def serving(rrd: str | Path, timeout_s: float = 30.0) -> Iterator[tuple[str, subprocess.Popen]]:
    """Serve ``rrd`` with ``rerun --serve-web`` (own process group) and yield (URL, process).

    The group is ended when the block exits, however it exits.
    """
    subprocess.run(["rerun", "analytics", "disable"], capture_output=True, check=False)
    web, grpc = free_port(), free_port()
    with tempfile.TemporaryFile() as log:
        server = subprocess.Popen(["rerun", str(rrd), "--serve-web", "--bind", "127.0.0.1",
                                   "--web-viewer-port", str(web), "--port", str(grpc)],
                                  stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True)
        try:
            _wait_port(web, server, timeout_s)
            _wait_port(grpc, server, timeout_s)
            yield viewer_url(web, grpc), server
        finally:
            stop_group(server)
