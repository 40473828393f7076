"""Synthetic rig logs written by ``mcap_ros2.writer`` (the generic writer other tools use).

The truth (stamps and values per topic, the messages dropped) is returned with the file,
from a fixed seed, so tests and the benchmark compare the reader against it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

from hopperid.ingest.writers import ROS2MSG

IMU_TOPICS = tuple(f"/rig/imu/s{i}" for i in range(1, 7))
FORCE_TOPIC = "/rig/force"
T0_NS = 1_700_000_000_000_000_000


@dataclass(frozen=True)
class RigTruth:
    """What was written: per topic the stamps [ns] and values (channels x samples)."""

    stamp_ns: dict[str, np.ndarray]
    values: dict[str, np.ndarray]
    dropped: dict[str, int]
    messages: int


def _imu(stamp: int, v: np.ndarray, frame: str) -> dict:
    sec, nsec = divmod(stamp, 1_000_000_000)
    vec = lambda a: {"x": float(a[0]), "y": float(a[1]), "z": float(a[2])}  # noqa: E731
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": frame},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": [-1.0] + [0.0] * 8,
        "angular_velocity": vec(v[3:6]), "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": vec(v[0:3]), "linear_acceleration_covariance": [0.0] * 9,
    }


def _wrench(stamp: int, v: np.ndarray, frame: str) -> dict:
    sec, nsec = divmod(stamp, 1_000_000_000)
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": frame},
        "wrench": {"force": dict(zip("xyz", map(float, v[:3]))), "torque": dict(zip("xyz", map(float, v[3:])))},
    }


def _truth(samples: int, rate_hz: float, drop_fraction: float, seed: int) -> RigTruth:
    rng = np.random.default_rng(seed)
    stamps, values, dropped = {}, {}, {}
    full = T0_NS + np.rint(np.arange(samples) * (1e9 / rate_hz)).astype(np.int64)
    for k, topic in enumerate(IMU_TOPICS + (FORCE_TOPIC,)):
        keep = np.ones(samples, bool)
        if drop_fraction:  # interior samples only: a drop at either end leaves no trace in the stamps
            idx = rng.choice(np.arange(1, samples - 1), size=int(drop_fraction * samples), replace=False)
            keep[idx] = False
        stamps[topic] = full[keep]
        v = rng.normal(size=(6, samples))
        if topic != FORCE_TOPIC:
            v[2] += 9.81
        values[topic] = v[:, keep]
        dropped[topic] = int((~keep).sum())
    return RigTruth(stamps, values, dropped, sum(s.size for s in stamps.values()))


def write_rig_file(path: str, samples: int, rate_hz: float = 1000.0, drop_fraction: float = 0.0, seed: int = 1, chunk_size: int = 1024 * 1024,
                   compression: str = "zstd") -> RigTruth:
    """Write 6 Imu topics and 1 WrenchStamped topic with ``mcap_ros2.writer``, its chunks
    compressed by ``compression`` ("zstd", "lz4" or "none").

    Imu channels are rows 0-2 linear_acceleration (z near +9.81 m/s^2), 3-5
    angular_velocity; wrench rows force xyz, torque xyz.
    """
    truth = _truth(samples, rate_hz, drop_fraction, seed)
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=CompressionType[compression.upper()])
        imu = w.register_msgdef("sensor_msgs/msg/Imu", ROS2MSG["sensor_msgs/msg/Imu"])
        wrench = w.register_msgdef("geometry_msgs/msg/WrenchStamped", ROS2MSG["geometry_msgs/msg/WrenchStamped"])
        events = sorted((int(t), k, i) for k, topic in enumerate(truth.stamp_ns) for i, t in enumerate(truth.stamp_ns[topic].tolist()))
        topics = list(truth.stamp_ns)
        for t, k, i in events:
            topic = topics[k]
            make, schema = (_wrench, wrench) if topic == FORCE_TOPIC else (_imu, imu)
            w.write_message(topic, schema, make(t, truth.values[topic][:, i], f"frame_{k}"), log_time=t, publish_time=t, sequence=i)
        w.finish()
    return truth


def synthetic_recording(samples: int = 500, seed: int = 3, rate_hz: float = 1000.0):
    """An in-memory recording: two Imu streams (one with accelerations only), a force
    (wrench.force.x only) and a Float64, random values (incl. -0.0, tiny and huge ones)."""
    from hopperid.ingest.recording import FLOAT64, IMU, KNOWN_CHANNELS, WRENCH, Recording, make_stream

    rng = np.random.default_rng(seed)
    stamps = T0_NS + np.rint(np.arange(samples) * (1e9 / rate_hz)).astype(np.int64)

    def stream(topic, mtype, channels=None):
        names = channels or [c for c, _ in KNOWN_CHANNELS[mtype]]
        v = rng.normal(size=(len(names), samples)) * 10.0 ** rng.integers(-300, 300, size=(len(names), samples))
        v[:, 0] = -0.0
        return make_stream(topic, mtype, "ros2", stamps, names, [dict(KNOWN_CHANNELS[mtype])[c] for c in names], v, "memory")

    return Recording(sources=("memory",), streams=(
        stream("/rig/imu/s1", IMU), stream("/rig/imu/s2", IMU, ["linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z"]),
        stream("/rig/force", WRENCH, ["wrench.force.x"]), stream("/rig/voltage", FLOAT64),
    ))
