"""Ingest benchmark: hopperid's MCAP reader against mcap_ros2's generic reader and
rerun's Rust MCAP loader.

    python benchmarks/bench_ingest.py [--samples 60000] [--runs 3] [--writers]

Writes 6 Imu + 1 WrenchStamped topics at 1 kHz (60 s: 420,000 messages) with
``mcap_ros2.writer``, then, in this one process, times ``hopperid.ingest.read_log`` (best
of ``--runs``), rerun's ``rr.chunk.McapReader`` (every chunk streamed), and
``mcap_ros2.reader.read_ros2_messages`` (one pass, collecting the same six channels and
the stamps), checks that hopperid and mcap_ros2 give the same values, and measures the
peak memory of ``read_log`` (tracemalloc, and the RSS of a fresh process) against the
size of the decoded arrays. End to end (subprocesses, start-up included, interleaved):
``hopperid ingest FILE`` against rerun's own loader ``rerun mcap convert FILE -o x.rrd``.
Then the decoded-log cache (``read_log_cached``): its first read (read + store) and a hit.
With ``--writers``, the same messages written by mcap's own ``Writer`` (zstd or lz4 or no
compression, 64 KiB to 1 MiB chunks, time or topic order) are read too.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mcap_ros2.reader import read_ros2_messages  # noqa: E402

from hopperid.ingest import read_log, write_log  # noqa: E402
from hopperid.ingest.logcache import ENV, read_log_cached  # noqa: E402
from tests.ingest.rig_files import write_rig_file  # noqa: E402

# VmHWM (peak RSS of this process image), not ru_maxrss: a child's ru_maxrss starts at its
# parent's RSS on Linux.
_RSS = """
import sys
from hopperid.ingest import read_log
def hwm():
    return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
before = hwm()
if sys.argv[2] == "read":
    rec = read_log(sys.argv[1])
print(hwm() - before)
"""


def _baseline(path: Path) -> tuple[float, dict[str, np.ndarray]]:
    t = time.perf_counter()
    out: dict[str, list] = {}
    for m in read_ros2_messages(str(path)):
        msg = m.ros_msg
        if hasattr(msg, "linear_acceleration"):
            a, w = msg.linear_acceleration, msg.angular_velocity
            row = (a.x, a.y, a.z, w.x, w.y, w.z)
        else:
            f, q = msg.wrench.force, msg.wrench.torque
            row = (f.x, f.y, f.z, q.x, q.y, q.z)
        out.setdefault(m.channel.topic, []).append(row)
    return time.perf_counter() - t, {k: np.array(v).T for k, v in out.items()}


def _times(n: int, path: Path) -> tuple[list[float], object, float]:
    """Wall times of ``n`` reads, the Recording, and the least CPU time of a read [s]
    (what the read costs when the machine is not shared)."""
    times, rec, cpu = [], None, float("inf")
    for _ in range(n):
        t, c = time.perf_counter(), time.process_time()
        rec = read_log(path)
        times.append(time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return times, rec, cpu


def _rerun_times(n: int, path: Path, messages: int) -> list[float]:
    import rerun as rr

    times = []
    for _ in range(n):
        t = time.perf_counter()
        rows = sum(chunk.num_rows for chunk in rr.chunk.McapReader(path).stream())
        times.append(time.perf_counter() - t)
    assert rows >= messages, f"rerun loaded {rows} rows of {messages} messages"
    return times


def _cli_times(n: int, path: Path, tmp: Path) -> dict[str, list[float]]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    argv = {"hopperid ingest FILE": [sys.executable, "-m", "hopperid", "ingest", str(path)],
            "hopperid ingest FILE, cache off": [sys.executable, "-m", "hopperid", "ingest", str(path)],
            "rerun mcap convert FILE": ["rerun", "mcap", "convert", str(path), "-o", str(tmp / "rerun.rrd")]}
    times: dict[str, list[float]] = {k: [] for k in argv}
    for _ in range(n):
        for name, cmd in argv.items():
            t = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT,
                           env={**env, "HOPPERID_LOG_CACHE": "off" if "off" in name else str(tmp / "cli-cache")})
            times[name].append(time.perf_counter() - t)
    return times


def _rss_kib(path: Path, what: str) -> int:
    out = subprocess.run([sys.executable, "-c", _RSS, str(path), what], capture_output=True, text=True, check=True, cwd=ROOT)
    return int(out.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=60_000, help="samples per topic (60,000: 60 s at 1 kHz)")
    parser.add_argument("--runs", type=int, default=3, help="timed runs of each reader (best taken)")
    parser.add_argument("--writers", action="store_true", help="also read the messages as written by mcap's own "
                        "writer with other chunk sizes, compressions and message orders")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (a shared machine: compare the ratios)")
    tmp = Path(tempfile.mkdtemp())
    path = tmp / "rig.mcap"
    t = time.perf_counter()
    truth = write_rig_file(str(path), samples=args.samples, seed=1)
    t_write_generic = time.perf_counter() - t
    n = truth.messages
    print(f"file: {n} messages, {path.stat().st_size / 1e6:.1f} MB; written by mcap_ros2.writer in {t_write_generic:.1f} s")

    times, rec, cpu = _times(args.runs, path)
    t_ours = min(times)
    t_rr = min(_rerun_times(args.runs, path, n))
    (t_base, base), (t_base2, _) = _baseline(path), _baseline(path)
    t_base = min(t_base, t_base2)
    for s in rec.streams:
        assert np.array_equal(s.values, base[s.topic]) and np.array_equal(s.values, truth.values[s.topic]), s.topic
    print(f"hopperid read_log:             {t_ours:7.3f} s  {n / t_ours / 1e6:6.3f} M messages/s "
          f"(best of 3; first {times[0]:.3f} s); CPU {cpu:.3f} s = {n / cpu / 1e6:.2f} M messages/s")
    print(f"rerun rr.chunk.McapReader:     {t_rr:7.3f} s  {n / t_rr / 1e6:6.3f} M messages/s (best of {args.runs}); "
          f"hopperid is {t_rr / t_ours:.2f}x rerun's speed (goal > 1; >= 1 M msg/s, <= 0.4 s)")
    print(f"mcap_ros2 read_ros2_messages:  {t_base:7.3f} s  {n / t_base / 1e6:6.3f} M messages/s (best of 2)")
    print(f"speed-up: {t_base / t_ours:.1f}x best vs best, {t_base / times[0]:.1f}x first pass (target >= 20x, goal >= 40x)")

    arrays = sum(s.values.nbytes + s.stamp_ns.nbytes + s.time_s.nbytes for s in rec.streams)
    tracemalloc.start()
    read_log(path)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = (_rss_kib(path, "read") - _rss_kib(path, "none")) * 1024
    print(f"decoded arrays {arrays / 1e6:.1f} MB; peak traced {peak / 1e6:.1f} MB = {peak / arrays:.2f}x; "
          f"peak RSS growth {rss / 1e6:.1f} MB = {rss / arrays:.2f}x (target <= 3x)")

    own = tmp / "own.mcap"
    t = time.perf_counter()
    write_log(rec, own)
    t_own = time.perf_counter() - t
    back = read_log(own)
    assert all(np.array_equal(a.values, b.values) and np.array_equal(a.stamp_ns, b.stamp_ns) for a, b in zip(rec.streams, back.streams))
    cli = _cli_times(args.runs, path, tmp)
    best = {k: min(v) for k, v in cli.items()}
    print("end to end, best of {}: ".format(args.runs) + "; ".join(f"{k} {v:.2f} s" for k, v in best.items())
          + f"; rerun / hopperid = {best['rerun mcap convert FILE'] / best['hopperid ingest FILE, cache off']:.2f} cold, "
          f"{best['rerun mcap convert FILE'] / best['hopperid ingest FILE']:.2f} from the decoded-log cache (goal > 1)")

    os.environ[ENV] = str(tmp / "cache")
    t = time.perf_counter()
    read_log_cached(path)
    t_store = time.perf_counter() - t
    t = time.perf_counter()
    hit = read_log_cached(path)
    t_hit = time.perf_counter() - t
    assert all(np.array_equal(a.values, b.values) for a, b in zip(rec.streams, hit.streams))
    print(f"decoded-log cache: first read + store {t_store:.3f} s; hit (content hash + .npz) {t_hit:.3f} s = "
          f"{t_ours / t_hit:.1f}x faster than decoding")
    print(f"hopperid write_log (ROS 2 MCAP): {t_own:.2f} s, {t_write_generic / t_own:.1f}x faster than mcap_ros2.writer; read back identical")
    if args.writers:
        other_writers(rec, tmp, args.runs)


#: Other writers' settings (mcap's own ``Writer``): chunk size, compression, message order.
WRITERS = {
    "zstd, 1 MiB chunks, time order": ({}, True),
    "zstd, 64 KiB chunks": ({"chunk_size": 65536}, True),
    "lz4, 768 KiB chunks (rosbag2's size)": ({"compression": "lz4", "chunk_size": 786432}, True),
    "no compression, 1 MiB chunks": ({"compression": "none"}, True),
    "zstd, 1 MiB chunks, topic after topic": ({}, False),
}


def _write_with_mcap(rec, path: Path, options: dict, time_ordered: bool) -> None:
    from mcap.writer import CompressionType, Writer

    from hopperid.ingest.ros2 import encode_cdr
    from hopperid.ingest.writers import ROS2MSG

    opts = dict(options)
    if "compression" in opts:
        opts["compression"] = {"lz4": CompressionType.LZ4, "none": CompressionType.NONE}[opts["compression"]]
    with open(path, "wb") as f:
        w = Writer(f, **opts)
        w.start("ros2", "bench_ingest")
        events = []
        for s in rec.streams:
            cid = w.register_channel(s.topic, "cdr", w.register_schema(s.message_type, "ros2msg", ROS2MSG[s.message_type].encode()))
            rows = encode_cdr(s.message_type, s.stamp_ns, s.channels, s.values, s.topic.rsplit("/", 1)[-1])
            events += [(t, cid, row) for t, row in zip(s.stamp_ns.tolist(), rows)]
        if time_ordered:
            events.sort(key=lambda e: (e[0], e[1]))
        for t, cid, row in events:
            w.add_message(cid, log_time=t, data=row.tobytes(), publish_time=t)
        w.finish()


def other_writers(rec, tmp: Path, runs: int) -> None:
    """read_log on the same messages written by mcap's own writer with other settings."""
    print("same messages, mcap's own writer (read_log, best of {}):".format(runs))
    for name, (options, ordered) in WRITERS.items():
        path = tmp / "writer.mcap"
        _write_with_mcap(rec, path, options, ordered)
        times, back, cpu = _times(runs, path)
        n = back.reads[0].messages_read
        assert all(np.array_equal(a.values, b.values) for a, b in zip(rec.streams, back.streams))
        print(f"  {name:<40} {min(times):6.3f} s {n / min(times) / 1e6:6.2f} M msg/s (CPU {cpu:.3f} s, "
              f"{n / cpu / 1e6:.2f} M msg/s), {path.stat().st_size / 1e6:.0f} MB")


if __name__ == "__main__":
    main()
