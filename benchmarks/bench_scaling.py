"""How ``hopperid identify`` grows with the record length and ``hopperid update`` with the
number of free parameters, against the reference workload of ``bench_commands.py``.

    python benchmarks/bench_scaling.py [--runs 3] [--lengths 30,60,120,240] [--free 2,4,8,12]

Simulates 1 kHz sweep + hammer pairs (seeds 1 and 2) of each length into a temporary
folder, then, in ``--runs`` rounds that each also run the reference workload (a fixed
numpy FFT loop, :data:`bench_commands.REFERENCE`), times as subprocesses (start-up
included, logs from a warm decoded-log cache, as a second command on the same logs):

- ``identify`` of each pair, with its peak resident memory (``wait4``'s ``ru_maxrss``,
  the largest of the command and the processes it forked) beside the size of the decoded
  arrays (every stream's stamps and values of both logs, as ``read_log`` returns them);
- ``update`` of the 60 s pair with 2, 4, 8 and 12 free parameters.

Prints medians of the wall times and of the rounds' ratios to the reference, and the load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_commands import MODEL, REFERENCE, SETUP, hopperid  # noqa: E402

FREE = {
    2: "support.c_z,rod.c",
    4: "support.c_x,support.c_y,support.c_z,rod.c",
    8: "support.c_x,support.c_y,support.c_z,support.b_x,support.b_y,support.b_z,rod.c,rod.b",
    12: "support.c_x,support.c_y,support.1.c_z,support.2.c_z,support.3.c_z,support.4.c_z,"
        "support.b_x,support.b_y,support.b_z,rod.c,rod.b,hopper.m",
}


def timed(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MiB] of one command."""
    t = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    err = proc.stderr.read().decode(errors="replace")
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):  # update exits 1 when the verdict is not clean
        raise RuntimeError(f"{' '.join(argv)} failed ({proc.returncode}): {err[-2000:]}")
    return wall, usage.ru_maxrss / 1024


def simulate(folder: Path, seconds: int) -> list[Path]:
    logs = []
    for test, seed in (("chirp", 1), ("hammer", 2)):
        path = folder / f"{test}-{seconds}s.mcap"
        subprocess.run(hopperid("simulate", str(MODEL), "--setup", str(SETUP), "--test", test,
                                "--duration-s", str(seconds), "--rate-hz", "1000", "--seed", str(seed),
                                "--out", str(path)),
                       check=True, capture_output=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        logs.append(path)
    return logs


def decoded_mib(logs: list[Path]) -> float:
    """Size of the decoded stamps and values of ``logs`` [MiB]."""
    from hopperid.ingest import read_log

    return sum(s.stamp_ns.nbytes + s.values.nbytes for p in logs for s in read_log(p).streams) / 2 ** 20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--lengths", default="30,60,120,240", help="record lengths [s]")
    parser.add_argument("--free", default="2,4,8,12", help="numbers of free parameters (2, 4, 8, 12)")
    args = parser.parse_args()
    lengths = [int(x) for x in args.lengths.split(",")]
    counts = [int(x) for x in args.free.split(",")]
    tmp = Path(tempfile.mkdtemp())
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HOPPERID_LOG_CACHE": str(tmp / "cache")}
    logs = {s: simulate(tmp, s) for s in sorted(set(lengths) | {60})}
    commands = {f"identify {s} s": hopperid("identify", *map(str, logs[s]), "--setup", str(SETUP))
                for s in lengths}
    commands |= {f"update {n} parameters (60 s)": hopperid("update", *map(str, logs[60]), "--setup", str(SETUP),
                                                         "--free", FREE[n], "--out", str(tmp / "updated.toml"))
                 for n in counts}
    for argv in commands.values():
        timed(argv, env)  # fills the decoded-log cache
    rounds = []
    for _ in range(args.runs):
        t = {"reference": timed([sys.executable, "-c", REFERENCE], env)}
        t |= {name: timed(argv, env) for name, argv in commands.items()}
        rounds.append(t)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'command (median of %d rounds)' % args.runs:<32} {'wall s':>7} {'x reference':>12} {'peak MiB':>9}"
          f" {'decoded MiB':>12}")
    for name in rounds[0]:
        wall = statistics.median(r[name][0] for r in rounds)
        ratio = statistics.median(r[name][0] / r["reference"][0] for r in rounds)
        rss = max(r[name][1] for r in rounds)
        decoded = f"{decoded_mib(logs[int(name.split()[1])]):12.0f}" if name.startswith("identify") else ""
        print(f"{name:<32} {wall:7.2f} {ratio:12.2f} {rss:9.0f} {decoded}")


if __name__ == "__main__":
    main()
