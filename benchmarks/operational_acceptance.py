"""Issue 25's acceptance over seeds, through the commands a user runs.

Run from the repository root: ``python benchmarks/operational_acceptance.py 21 22 23``.

Per seed: ``hopperid simulate data/models/scaled_hopper.toml --setup data/setup.toml --test
operating --duration-s 300 --rate-hz 200 --seed S --true <the worn rig TRUE>`` (the magnet's
lines at 7.96, 15.92 and 23.88 Hz, the flow's random force at the outlet, accelerometers
only), then ``hopperid identify LOG --setup data/setup.toml --json`` (output-only
automatically: the log has no force stream). Each identified mode is matched to the
nearest true mode of the log's truth sidecar: the count within 0.5 % in frequency and 20 %
in damping, the harmonics listed, any mode at a line, any true mode matched twice (a
spurious mode) and each mode's errors [%]; the identify command's wall time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.acceptance.rig_logs import TRUE  # noqa: E402

LINES_HZ = np.array([1, 2, 3]) * 50 / (2 * np.pi)


def hopperid(*args: str) -> str:
    """Run a hopperid command of this checkout; its stdout."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "hopperid", *args], check=True, text=True,
                          capture_output=True, env=env, cwd=ROOT).stdout


def one_seed(seed: int, folder: Path) -> str:
    log = folder / f"operating_{seed}.mcap"
    hopperid("simulate", "data/models/scaled_hopper.toml", "--setup", "data/setup.toml",
             "--test", "operating", "--duration-s", "300", "--rate-hz", "200", "--seed",
             str(seed), "--true", ",".join(f"{k}={v:g}" for k, v in TRUE.items()), "--out", str(log))
    t0 = time.perf_counter()
    doc = json.loads(hopperid("identify", str(log), "--setup", "data/setup.toml", "--json"))
    wall = time.perf_counter() - t0
    truth = json.loads(log.with_suffix(".truth.json").read_text(encoding="utf-8"))
    f_true, z_true = np.array(truth["frequency_hz"]), np.array(truth["damping_ratio"])
    cells, good, matched = [], 0, []
    for m in doc["modes"]:
        k = int(np.argmin(np.abs(np.log(f_true / m["frequency_hz"]))))
        df, dz = m["frequency_hz"] / f_true[k] - 1, m["damping_ratio"] / z_true[k] - 1
        matched.append(k)
        good += abs(df) < 0.005 and abs(dz) < 0.2
        cells.append(f"{k + 1}:{100 * df:+.2f}%/{100 * dz:+.0f}%")
    lines = [round(h["frequency_hz"], 3) for h in doc["harmonics"]]
    at_line = [m["frequency_hz"] for m in doc["modes"]
               if np.any(np.abs(m["frequency_hz"] / LINES_HZ - 1) < 0.003)]
    return (f"seed {seed}: {good}/7 within 0.5 %/20 %; harmonics {lines}; modes at a line "
            f"{at_line}; spurious {len(matched) - len(set(matched))}; identify {wall:.1f} s; "
            f"modes {' '.join(cells)}")


def main() -> int:
    seeds = [int(s) for s in sys.argv[1:]] or [21, 22, 23, 24, 25, 26]
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            print(one_seed(seed, Path(tmp)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
