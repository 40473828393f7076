"""The default test suite on a fresh clone, fully cold, with other processes holding cores,
beside the reference workload of ``bench_commands.py`` (issue 27: the suite under 2 minutes
on a fresh clone on a loaded 2-core machine).

    python benchmarks/bench_suite.py [--runs 3] [--busy 0,1] [--workers auto,2] [--source .]

Each run clones ``--source`` (its committed HEAD; default this checkout) into a new
temporary folder, so there is no ``.cache/`` and every rig log is simulated, and points
``XDG_CACHE_HOME`` at a new empty folder, so every log is decoded. It then:

1. runs the reference workload (:data:`bench_commands.REFERENCE`, a fixed numpy FFT loop,
   about 1 s on an idle core of this machine) three times with nothing of ours running:
   how fast the machine is in these minutes (it is a shared virtual machine, and the same
   suite has cost 137-209 s of CPU on it from one run to another);
2. starts ``busy`` processes that spin a core each (``python -c "while True: pass"``) and
   waits 3 s;
3. runs ``python -m pytest -q -p no:cacheprovider`` in the clone (``-n WORKERS`` unless
   ``auto``, the suite's default), ``PYTHONPATH`` the clone, and stops the spinners.

The runs alternate over every ``(busy, workers)`` pair. Printed per run: the suite's wall
time, its user + system CPU (``wait4``, the workers included), the load average before and
after, the reference's median and the wall time in references; then the medians per pair.
Times are wall-clock [s]; nothing is asserted.
"""

from __future__ import annotations

import argparse
import itertools
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_commands import REFERENCE  # noqa: E402

SPIN = "while True: pass"
#: Seconds the spinning processes run before the suite starts.
SETTLE_S = 3.0


@dataclass(frozen=True)
class SuiteRun:
    """One cold suite: wall [s], user + system CPU [s], load averages, reference [s]."""

    busy: int
    workers: str
    wall_s: float
    cpu_s: float
    load_before: float
    load_after: float
    reference_s: float
    summary: str
    returncode: int


def reference_s(env: dict[str, str], repeats: int = 3) -> float:
    """Median wall time [s] of the reference workload, each in its own interpreter."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", REFERENCE], env=env, check=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def cold_suite(source: Path, busy: int, workers: str) -> SuiteRun:
    """Clone ``source``, then run its default suite fully cold beside ``busy`` spinners."""
    with tempfile.TemporaryDirectory(prefix="hopperid-suite-") as tmp:
        clone, cache = Path(tmp) / "clone", Path(tmp) / "xdg-cache"
        subprocess.run(["git", "clone", "-q", str(source), str(clone)], check=True)
        cache.mkdir()
        env = {k: v for k, v in os.environ.items() if k != "HOPPERID_LOG_CACHE"}
        env |= {"PYTHONPATH": str(clone), "XDG_CACHE_HOME": str(cache)}
        ref = reference_s(env)
        spinners = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(busy)]
        try:
            time.sleep(SETTLE_S if busy else 0.0)
            load_before = os.getloadavg()[0]
            argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
            argv += [] if workers == "auto" else ["-n", workers]
            t = time.perf_counter()
            proc = subprocess.Popen(argv, cwd=clone, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
            out = proc.stdout.read()
            _, status, usage = os.wait4(proc.pid, 0)
            wall = time.perf_counter() - t
            load_after = os.getloadavg()[0]
        finally:
            for s in spinners:
                s.kill()
                s.wait()
        lines = [ln for ln in out.splitlines() if " passed" in ln or " failed" in ln or " error" in ln]
        return SuiteRun(busy, workers, wall, usage.ru_utime + usage.ru_stime, load_before,
                        load_after, ref, lines[-1].strip() if lines else out[-300:],
                        os.waitstatus_to_exitcode(status))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=3, help="runs of each (busy, workers) pair")
    p.add_argument("--busy", default="0,1", help="spinning processes, comma-separated")
    p.add_argument("--workers", default="auto,2", help="-n values, comma-separated (auto: the suite's default)")
    p.add_argument("--source", type=Path, default=ROOT, help="the repository cloned (its HEAD)")
    args = p.parse_args(argv)
    if shutil.which("git") is None:
        raise SystemExit("git is needed to clone the checkout")
    pairs = list(itertools.product([int(b) for b in args.busy.split(",")],
                                   [w.strip() for w in args.workers.split(",")]))
    runs: list[SuiteRun] = []
    print(f"{'busy':>4} {'workers':>7} {'wall s':>7} {'CPU s':>6} {'load':>11} {'ref s':>6} "
          f"{'x ref':>6}  summary", flush=True)
    for _ in range(args.runs):
        for busy, workers in pairs:
            r = cold_suite(args.source, busy, workers)
            runs.append(r)
            print(f"{r.busy:>4} {r.workers:>7} {r.wall_s:7.1f} {r.cpu_s:6.0f} "
                  f"{r.load_before:4.1f}->{r.load_after:4.1f} {r.reference_s:6.2f} "
                  f"{r.wall_s / r.reference_s:6.0f}  {r.summary}", flush=True)
    print(f"\nmedians of {args.runs} runs{'':<14}{'wall s':>7} {'CPU s':>6} {'x ref':>6}")
    for busy, workers in pairs:
        mine = [r for r in runs if (r.busy, r.workers) == (busy, workers)]
        print(f"busy {busy}, workers {workers:<8}{'':<12}"
              f"{statistics.median(r.wall_s for r in mine):7.1f} "
              f"{statistics.median(r.cpu_s for r in mine):6.0f} "
              f"{statistics.median(r.wall_s / r.reference_s for r in mine):6.0f}")
    failed = [r for r in runs if r.returncode != 0]
    if failed:
        print(f"{len(failed)} runs did not pass: {', '.join(r.summary for r in failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
