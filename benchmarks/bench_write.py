"""MCAP writing: our vectorised writer (``hopperid.ingest.mcap_write``, used by
``write_ros2_mcap``) against the mcap library's ``Writer``, one ``add_message`` per message
(the reference of tests/ingest/test_mcap_write.py), same process, same recordings.

    python benchmarks/bench_write.py [--runs 3] [--logs hammer operating]

The recordings are the virtual-rig logs of tests/acceptance/rig_logs.py (``hammer``: 120 s,
``operating``: 300 s; simulated on first use, then from the rig-log cache), read back with
``read_log``. For each: CPU time [s] of writing it (best of ``--runs``,
``time.process_time``), both files checked byte-identical, and the ratio library / ours.
"""

from __future__ import annotations

import argparse
import functools
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.ingest import read_log
from hopperid.ingest.writers import write_ros2_mcap
from tests.acceptance.rig_logs import Campaign
from tests.ingest.test_mcap_write import _library_mcap

CHUNK_SIZE = 1024 * 1024


def _cpu(write, runs: int) -> float:
    best = float("inf")
    for _ in range(runs):
        t = time.process_time()
        write()
        best = min(best, time.process_time() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--logs", nargs="+", default=["hammer", "operating"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        campaign = Campaign(folder)
        print(f"{'log':<12}{'messages':>10}{'MB':>8}{'library s':>11}{'ours s':>9}{'ratio':>8}  identical")
        for name in args.logs:
            rec = read_log(campaign.log(name))
            ours, lib = folder / "ours.mcap", folder / "library.mcap"
            t_ours = _cpu(functools.partial(write_ros2_mcap, rec, ours, chunk_size=CHUNK_SIZE), args.runs)
            t_lib = _cpu(functools.partial(_library_mcap, rec, lib, "ros2", CHUNK_SIZE), args.runs)
            same = ours.read_bytes() == lib.read_bytes()
            n = sum(s.samples for s in rec.streams)
            print(f"{name:<12}{n:>10}{ours.stat().st_size / 1e6:>8.1f}{t_lib:>11.3f}{t_ours:>9.3f}{t_lib / t_ours:>8.2f}  {same}")


if __name__ == "__main__":
    main()
