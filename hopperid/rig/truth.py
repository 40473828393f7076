"""What the virtual rig did: the truth a test or an identification is checked against.

Written next to each log as a sidecar JSON file (``LOG`` -> ``LOG`` with the suffix
``.truth.json``, e.g. ``chirp.mcap`` -> ``chirp.truth.json``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

TRUTH_SUFFIX = ".truth.json"


@dataclass(frozen=True)
class StreamTruth:
    """What happened to one stream.

    Attributes
    ----------
    topic : str
    kind : str
        ``"imu"`` or ``"force"``.
    dropped_indices : tuple of int
        Indices (in the full, undropped sample sequence) of the messages dropped.
    clock_offset_s : float
        Offset added to every stamp [s].
    channels : tuple of dict
        Per channel: ``name``, ``unit``, ``noise_density``, ``full_scale``, ``bits``,
        ``lsb``, ``clipped`` (samples at +-full scale).
    """

    topic: str
    kind: str
    dropped_indices: tuple[int, ...]
    clock_offset_s: float
    channels: tuple[dict[str, Any], ...]

    @property
    def dropped(self) -> int:
        """Number of messages dropped."""
        return len(self.dropped_indices)


@dataclass(frozen=True)
class Truth:
    """The rig's settings and the true system behind a simulated log.

    Attributes
    ----------
    test : str
        ``"chirp"``, ``"stepped-sine"``, ``"random"`` or ``"hammer"``.
    seed : int
    model_source : str
        The nominal model file.
    setup_source : str
    true_parameters : dict of str -> float
        Parameters set differently from the model file (SI units).
    nominal_parameters : dict of str -> float
        Their values in the model file.
    frequency_hz, damping_ratio : tuple of float
        Modes of the true model: natural frequencies ``|lambda| / 2 pi`` [Hz] (what
        hopperid identifies) and damping ratios, in the order of the undamped modes.
    settings : dict
        Every rig setting used (rate, duration, oversampling, filter, amplitudes, ...).
    excitation : dict
        What drove the rig: name, topic, generalized force, and the signal's parameters
        (sweep, schedule, impact onsets and peaks, hammer direction).
    streams : tuple of StreamTruth
    start_ns : int
        Stamp of the first sample before clock offsets [ns].
    faults : dict
        The sensors' lab faults (:class:`hopperid.rig.sensors.LabFaults` as a dict:
        ``position_offsets_m`` per sensor [m], ``sensitivity`` per channel (true over
        declared), ``delays_s`` per sensor [s], ``panel`` with its ``channel``,
        ``frequency_hz`` and ``damping_ratio``); empty for perfect sensors.
    """

    test: str
    seed: int
    model_source: str
    setup_source: str
    true_parameters: dict[str, float]
    nominal_parameters: dict[str, float]
    frequency_hz: tuple[float, ...]
    damping_ratio: tuple[float, ...]
    settings: dict[str, Any]
    excitation: dict[str, Any]
    streams: tuple[StreamTruth, ...] = field(default=())
    start_ns: int = 0
    faults: dict[str, Any] = field(default_factory=dict)

    def stream(self, topic: str) -> StreamTruth:
        """The truth of ``topic``'s stream."""
        for s in self.streams:
            if s.topic == topic:
                return s
        raise KeyError(f"no stream {topic!r}; topics: {', '.join(s.topic for s in self.streams)}")


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def truth_to_dict(truth: Truth) -> dict[str, Any]:
    """A JSON-ready dict of ``truth``."""
    return _plain(asdict(truth))


def truth_path(log_path: str | Path) -> Path:
    """The sidecar path of a log: its suffix replaced by ``.truth.json``.

    Parameters
    ----------
    log_path : str or Path
        The log file.
    """
    return Path(log_path).with_suffix(TRUTH_SUFFIX)


def write_truth(truth: Truth, log_path: str | Path) -> Path:
    """Write ``truth`` next to ``log_path`` (sorted keys, deterministic); return the path.

    Parameters
    ----------
    truth : Truth
        The simulated test's true parameters and modes.
    log_path : str or Path
        The log the sidecar describes.
    """
    path = truth_path(log_path)
    path.write_text(json.dumps(truth_to_dict(truth), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def read_truth(path: str | Path) -> Truth:
    """Read a sidecar written by :func:`write_truth` (or the log path beside it).

    Parameters
    ----------
    path : str or Path
        The ``.truth.json`` sidecar, or the log it sits beside.
    """
    path = Path(path)
    if not path.name.endswith(TRUTH_SUFFIX):
        path = truth_path(path)
    raw = json.loads(path.read_text(encoding="utf-8"))
    streams = tuple(StreamTruth(s["topic"], s["kind"], tuple(s["dropped_indices"]), s["clock_offset_s"],
                                tuple(s["channels"])) for s in raw.pop("streams"))
    raw["frequency_hz"], raw["damping_ratio"] = tuple(raw["frequency_hz"]), tuple(raw["damping_ratio"])
    return Truth(**raw, streams=streams)
