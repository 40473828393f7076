"""The suite's simulated rig logs, cold: CPU time of simulating each and of writing it.

    python benchmarks/bench_rig_logs.py [--runs 3] [--logs sweep operating_1khz]
    python benchmarks/bench_rig_logs.py --through-cache


The logs are the eleven of the campaign (``tests/acceptance/rig_logs.py``, ``LOGS``) and
the 90 s at 1 kHz operating log of ``operational_channels`` (``operating_1khz``), each
simulated by ``simulate_test`` and written as ROS 2 MCAP by ``write_log``, no rig-log
cache. For each: the CPU time [s] (``time.process_time``, best of ``--runs``) of the
simulation and of the writing, and the sha256 of the file's first 16 hex digits, so that
two checkouts (run this script of each, the same minutes) can be compared for time and
for bytes. ``--through-cache``: instead, the CPU [s] of what a fresh clone's suite does,
once: ``operational_channels`` (simulated, written, read back) and the campaign's eleven
logs (simulated, written, copied) into an empty rig-log cache.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.ingest import load_setup, write_log  # noqa: E402
from hopperid.model import read_model  # noqa: E402
from hopperid.rig.simulate import simulate_test  # noqa: E402
from tests.acceptance.rig_logs import LOGS, MODEL_FILE, SETUP_FILE, TRUE, LogSpec, Campaign  # noqa: E402

OPERATING_1KHZ = LogSpec("operating", 41, TRUE, duration_s=90.0, rate_hz=1000.0)


def _best(run, runs: int):
    best, out = float("inf"), None
    for _ in range(runs):
        t = time.process_time()
        out = run()
        best = min(best, time.process_time() - t)
    return best, out


def measure(spec: LogSpec, model, setup, path: Path, runs: int) -> tuple[float, float, str]:
    """CPU [s] of simulating and of writing ``spec``; the file's digest."""
    sim_s, (recording, _) = _best(lambda: simulate_test(
        model, setup, spec.test, duration_s=spec.duration_s, rate_hz=spec.rate_hz,
        band_hz=spec.band_hz, seed=spec.seed, true_parameters=spec.true, options=spec.options,
        drops=spec.drops), runs)
    write_s, _ = _best(lambda: write_log(recording, path, format="ros2"), runs)
    return sim_s, write_s, hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def through_cache() -> None:
    """Print the CPU [s] of the 1 kHz operating log and of the eleven campaign logs, cold."""
    import tests.acceptance.rig_logs as rl

    with tempfile.TemporaryDirectory() as tmp:
        rl.RIG_CACHE = Path(tmp) / "cache"
        t = time.process_time()
        rl.operational_channels(seed=OPERATING_1KHZ.seed, duration_s=OPERATING_1KHZ.duration_s,
                                rate_hz=OPERATING_1KHZ.rate_hz)
        operating_s = time.process_time() - t
        campaign = Campaign(Path(tmp))
        t = time.process_time()
        for name in list(LOGS)[:11]:
            campaign.log(name)
        print(f"operational_channels cold {operating_s:.2f} s CPU; 11 campaign logs cold "
              f"{time.process_time() - t:.2f} s CPU")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--logs", nargs="*", default=[*LOGS, "operating_1khz"])
    parser.add_argument("--through-cache", action="store_true")
    args = parser.parse_args()
    if args.through_cache:
        return through_cache()
    model = read_model(MODEL_FILE)
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Campaign(Path(tmp))
        setups = {**campaign.setups, "operating_1khz": load_setup(SETUP_FILE)}
        print(f"{'log':<16}{'simulate s':>11}{'write s':>9}{'total s':>9}  sha256")
        totals = {"campaign": [0.0, 0.0], "operating_1khz": [0.0, 0.0]}
        for name in args.logs:
            spec = OPERATING_1KHZ if name == "operating_1khz" else LOGS[name]
            setup = setups["operating_1khz" if name == "operating_1khz" else spec.setup]
            sim_s, write_s, digest = measure(spec, model, setup, Path(tmp) / f"{name}.mcap", args.runs)
            group = totals["operating_1khz" if name == "operating_1khz" else "campaign"]
            group[0], group[1] = group[0] + sim_s, group[1] + write_s
            print(f"{name:<16}{sim_s:>11.3f}{write_s:>9.3f}{sim_s + write_s:>9.3f}  {digest}")
        for group, (sim_s, write_s) in totals.items():
            print(f"{'= ' + group:<16}{sim_s:>11.3f}{write_s:>9.3f}{sim_s + write_s:>9.3f}")


if __name__ == "__main__":
    main()
