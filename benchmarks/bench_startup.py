"""Start-up benchmark: ``hopperid --help`` and ``hopperid modes MODEL`` against ``python -c pass``.

    python benchmarks/bench_startup.py [--runs 7]

Each command runs ``--runs`` times as a subprocess, interleaved with its anchor (so a load
change hits both alike); prints the best and the median wall time and the ratio to
``python -c pass`` (goals: ``--help`` <= 0.3 s, ``modes`` <= 0.4 s). ``python -c "import
numpy"`` is printed too: the floor of any command that computes. The machine's load
average is printed first: it is shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "data" / "models" / "scaled_hopper.toml"
COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "hopperid --help": [sys.executable, "-m", "hopperid", "--help"],
    "hopperid modes MODEL": [sys.executable, "-m", "hopperid", "modes", str(MODEL)],
    "hopperid modes MODEL --json": [sys.executable, "-m", "hopperid", "modes", str(MODEL), "--json"],
}
GOALS = {"hopperid --help": 0.3, "hopperid modes MODEL": 0.4}


def wall(argv: list[str]) -> float:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=ROOT, env=env)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    times: dict[str, list[float]] = {k: [] for k in COMMANDS}
    for name, argv in COMMANDS.items():
        wall(argv)  # warm the file cache
    for _ in range(args.runs):
        for name, argv in COMMANDS.items():
            times[name].append(wall(argv))
    anchor = min(times["python -c pass"])
    print(f"{'command':<30} {'best s':>8} {'median s':>9} {'x python -c pass':>17}  goal")
    for name, t in times.items():
        goal = GOALS.get(name)
        verdict = "" if goal is None else f"<= {goal} s: {'met' if min(t) <= goal else 'NOT met'}"
        print(f"{name:<30} {min(t):8.3f} {statistics.median(t):9.3f} {min(t) / anchor:17.1f}  {verdict}")


if __name__ == "__main__":
    main()
