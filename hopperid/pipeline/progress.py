"""Progress of the long steps, for the command line.

The library takes a :class:`Progress` argument and is silent by default
(:data:`SILENT`); the CLI passes a :class:`StderrProgress`. No tqdm: a step timer and a
"n/N" counter are all the pipeline needs, and they must stay off stdout (which carries the
summary or ``--json``).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from typing import TextIO


class Progress:
    """Silent progress: the interface, doing nothing."""

    @contextlib.contextmanager
    def step(self, label: str) -> Iterator[None]:
        """Time the enclosed block as one step called ``label``."""
        yield

    def count(self, done: int, total: int, label: str = "") -> None:
        """Report ``done`` of ``total`` items (``label``: the last item's name/state)."""

    def note(self, text: str) -> None:
        """Report one line."""


SILENT = Progress()


class StderrProgress(Progress):
    """Progress lines on a text stream (stderr by default).

    Parameters
    ----------
    stream : text file, optional
        Where to write; ``sys.stderr`` at call time when None.
    prefix : str
        Put before every line (e.g. ``"hopperid run: "``).
    """

    def __init__(self, stream: TextIO | None = None, prefix: str = "", width: int = 20):
        self._stream = stream
        self._prefix = prefix
        self._width = width
        self._started: float | None = None

    def _write(self, text: str) -> None:
        stream = self._stream or sys.stderr
        stream.write(f"{self._prefix}{text}\n")
        stream.flush()

    @contextlib.contextmanager
    def step(self, label: str) -> Iterator[None]:
        start = time.perf_counter()
        self._write(f"{label} ...")
        try:
            yield
        except BaseException:
            self._write(f"{label}: failed after {time.perf_counter() - start:.1f} s")
            raise
        self._write(f"{label}: done in {time.perf_counter() - start:.1f} s")

    def count(self, done: int, total: int, label: str = "") -> None:
        """A bar with the count, the share done and the time left at the rate so far."""
        now = time.perf_counter()
        if self._started is None or done <= 1:
            self._started = now
        filled = int(round(self._width * done / max(total, 1)))
        bar = "#" * filled + "-" * (self._width - filled)
        elapsed = now - self._started
        eta = f", about {elapsed / (done - 1) * (total - done):.0f} s left" if 1 < done < total \
            else ""
        self._write(f"[{bar}] {done}/{total} ({100 * done / max(total, 1):.0f} %){eta} "
                    f"{label}".rstrip())

    def note(self, text: str) -> None:
        self._write(text)
