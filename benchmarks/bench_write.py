"""ROS 2 MCAP writing: the message records built at once against one ``add_message`` each.

    python benchmarks/bench_write.py [--duration-s 120] [--runs 3]

Simulates the virtual rig's hammer test (bundled setup and model, 200 Hz, seed 2, 8 x
oversampled: the acceptance campaign's ``hammer`` log), then writes it with
``hopperid.ingest.write_log`` (records, message indexes and chunks built for all messages
at once) and with mcap's ``Writer.add_message`` called message by message (the reference
``hopperid.ingest.writers._add_one_by_one``), checks that the two files are the same bytes
and prints the CPU time of each (best of ``--runs``, one BLAS thread).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.ingest import load_setup, writers  # noqa: E402
from hopperid.model import read_model  # noqa: E402
from hopperid.rig.simulate import RigOptions, simulate_test  # noqa: E402


def _cpu(write, recording, path: Path, runs: int) -> float:
    best = float("inf")
    for _ in range(runs):
        t = time.process_time()
        write(recording, path)
        best = min(best, time.process_time() - t)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=120.0, help="record length [s]")
    parser.add_argument("--runs", type=int, default=3, help="timed writes of each kind (best taken)")
    args = parser.parse_args()
    setup = load_setup(ROOT / "data" / "setup.toml")
    recording, _ = simulate_test(read_model(setup.model), setup, "hammer", duration_s=args.duration_s,
                                 rate_hz=200.0, seed=2, options=RigOptions(oversample=8))
    messages = sum(s.samples for s in recording.streams)
    tmp = Path(tempfile.mkdtemp())
    at_once = _cpu(writers.write_ros2_mcap, recording, tmp / "at_once.mcap", args.runs)
    bulk = writers._add_in_chunks
    writers._add_in_chunks = writers._add_one_by_one
    try:
        one_by_one = _cpu(writers.write_ros2_mcap, recording, tmp / "one_by_one.mcap", args.runs)
    finally:
        writers._add_in_chunks = bulk
    same = (tmp / "at_once.mcap").read_bytes() == (tmp / "one_by_one.mcap").read_bytes()
    print(f"{messages} messages, {(tmp / 'at_once.mcap').stat().st_size / 1e6:.1f} MB; "
          f"same bytes: {same}")
    print(f"write_log at once {at_once:.2f} s CPU; add_message one by one {one_by_one:.2f} s CPU; "
          f"{one_by_one / at_once:.1f}x")


if __name__ == "__main__":
    main()
