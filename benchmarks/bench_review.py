"""Benchmark: write the review of two 60 s logs, 7 streams each (6 Imu x 6 channels + 1 force,
1 kHz), with bulk logging; compare with logging one stream row by row.

Run: ``python benchmarks/bench_review.py`` (target: bulk <= 2 s).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr

from hopperid.review import ReviewInputs, StreamTrace, write_review
from hopperid.review.paths import TIME, stream_path

RATE_HZ, DURATION_S = 1000.0, 60.0
IMU = tuple(f"linear_acceleration.{a}" for a in "xyz") + tuple(f"angular_velocity.{a}" for a in "xyz")


def traces(log: str, seed: int) -> tuple[StreamTrace, ...]:
    rng = np.random.default_rng(seed)
    t = np.arange(int(RATE_HZ * DURATION_S)) / RATE_HZ
    out = [StreamTrace(log=log, topic=f"/rig/imu/s{k}", time_s=t, channels=IMU, units=("m/s^2",) * 3 + ("rad/s",) * 3,
                       values=rng.standard_normal((6, t.size)), gap_index=[], gap_missing=[], clipped_index=([],) * 6)
           for k in range(1, 7)]
    out.append(StreamTrace(log=log, topic="/rig/force", time_s=t, channels=("wrench.force.x",), units=("N",),
                           values=rng.standard_normal((1, t.size)), gap_index=[], gap_missing=[], clipped_index=([],)))
    return tuple(out)


def row_by_row(trace: StreamTrace, path: Path) -> None:
    rec = rr.RecordingStream("bench_rows")
    rec.save(path)
    for c, ch in enumerate(trace.channels):
        entity = f"{stream_path(trace.log, trace.topic)}/{ch}"
        for t, v in zip(trace.time_s, trace.values[c]):
            rec.set_time(TIME, duration=t)
            rr.log(entity, rr.Scalars(v), recording=rec)
    rec.flush()
    rec.disconnect()


def main() -> None:
    inputs = ReviewInputs(streams=traces("log1", 1) + traces("log2", 2))
    scalars = sum(t.values.size for t in inputs.streams)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_review(inputs, Path(d) / "bulk.rrd")
        bulk = time.perf_counter() - t0
        one = inputs.streams[0]
        t0 = time.perf_counter()
        write_review(ReviewInputs(streams=(one,)), Path(d) / "one_bulk.rrd")
        one_bulk = time.perf_counter() - t0
        t0 = time.perf_counter()
        row_by_row(one, Path(d) / "rows.rrd")
        rows = time.perf_counter() - t0
    print(f"bulk: 14 streams, {scalars:,} scalars in {bulk:.2f} s ({scalars / bulk / 1e6:.1f} M/s); target <= 2 s")
    print(f"one stream ({one.values.size:,} scalars): bulk {one_bulk:.3f} s, row by row {rows:.2f} s, "
          f"ratio {rows / one_bulk:.0f}x")


if __name__ == "__main__":
    main()
