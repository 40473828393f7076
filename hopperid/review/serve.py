"""Serve a recording to the rerun web viewer on 127.0.0.1: the viewer from ``rerun
--serve-web`` (a child process group, ended on exit), the recording over plain HTTP from
this process, and the viewer URL that opens it.

The file is not handed to the rerun server: once rerun 0.41's server has read a file, one of
its threads spins a whole core (idle, no viewer connected; the busy loop of
rerun-io/rerun#10944), which on a 2-core machine slows the browser's loading by seconds.
Without a file the server idles, and the viewer fetches the ``.rrd`` itself (``?url=``).
"""

from __future__ import annotations

import contextlib
import http.server
import os
import signal
import socket
import subprocess
import tempfile
import threading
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


def viewer_url(web_port: int, recording_url: str) -> str:
    """The web viewer's URL that opens the recording at ``recording_url``."""
    return f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(recording_url, safe='')}"


def _file_handler(path: Path) -> type[http.server.BaseHTTPRequestHandler]:
    """A request handler that serves ``path`` at ``/<its name>`` (404 else), readable from
    the viewer's page on another port."""
    class OneFile(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:   # noqa: N802 (the http.server name)
            if urllib.parse.urlsplit(self.path).path != f"/{urllib.parse.quote(path.name)}":
                self.send_error(404)
                return
            data = path.read_bytes()
            self.send_response(200)
            self.send_header("Content-Type", "application/octet-stream")
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Access-Control-Allow-Origin", "*")
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, format: str, *args: object) -> None:   # quiet: the URL line is the output
            pass

    return OneFile


def _start_without_signals(thread: threading.Thread) -> None:
    """Start ``thread`` (and the threads it starts) with SIGINT, SIGTERM and SIGHUP blocked,
    so that the kernel delivers them to the main thread: one delivered to another thread
    would not interrupt the main thread's wait for the rerun server."""
    if not hasattr(signal, "pthread_sigmask"):
        thread.start()
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
    try:
        thread.start()   # a new thread inherits its creator's signal mask
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def file_server(path: Path) -> Iterator[str]:
    """Serve ``path`` over HTTP on 127.0.0.1 from a thread of this process; yield its URL."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _file_handler(path))
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, name="hopperid-rrd-http", daemon=True)
    _start_without_signals(thread)
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/{urllib.parse.quote(path.name)}"
    finally:
        server.shutdown()
        server.server_close()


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


def proxy_url(grpc_port: int) -> str:
    """The recording URL of a rerun server that read the file itself (its gRPC proxy)."""
    return f"rerun+http://127.0.0.1:{grpc_port}/proxy"


@contextlib.contextmanager
def serving(rrd: str | Path, timeout_s: float = 30.0,
            rerun_reads_file: bool = False) -> Iterator[tuple[str, subprocess.Popen]]:
    """Serve ``rrd`` to the web viewer of ``rerun --serve-web`` (own process group) and
    yield (viewer URL, rerun process).

    The recording is served from this process (:func:`file_server`), or with
    ``rerun_reads_file`` given to the rerun server as ``rerun FILE --serve-web`` does (to
    compare, in benchmarks); the group and the file server are ended when the block exits,
    however it exits.
    """
    subprocess.run(["rerun", "analytics", "disable"], capture_output=True, check=False)
    web, grpc = free_port(), free_port()
    with contextlib.ExitStack() as stack:
        recording = proxy_url(grpc) if rerun_reads_file else stack.enter_context(file_server(Path(rrd)))
        log = stack.enter_context(tempfile.TemporaryFile())
        server = subprocess.Popen(["rerun", *([str(rrd)] if rerun_reads_file else []), "--serve-web", "--bind",
                                   "127.0.0.1", "--web-viewer-port", str(web), "--port", str(grpc)],
                                  stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True)
        try:
            _wait_port(web, server, timeout_s)
            _wait_port(grpc, server, timeout_s)
            yield viewer_url(web, recording), server
        finally:
            stop_group(server)
