"""The virtual-rig campaign behind the acceptance tests and ``benchmarks/bench_identify.py``.

Every log is simulated by :func:`hopperid.rig.simulate.simulate_test` on the scaled hopper
with :data:`TRUE` (a worn rig, not the model file's values) and a fixed seed; the oracle of
every test is the rig's :class:`~hopperid.rig.truth.Truth` and the true model behind it.

Scenarios (:data:`LOGS`)
------------------------
- ``sweep``: 60 s linear chirp 2-45 Hz of the magnet (0.5 N, the rig's default, which keeps
  the rod accelerometer within its +-16 g), 200 Hz, the bundled setup's sensors
  (300e-6 m/s^2/sqrt(Hz), 16 bits).
- ``hammer``: 120 s of impacts (10) at the setup's hammer point, oversample 8 (as the
  bundled sample campaign, ``data/make_sample_data.py``, but twice as long).
- ``quiet_sweep``: the sweep on a low-noise setup (:func:`quiet_setup_text`: IEPE-grade
  100e-6 m/s^2/sqrt(Hz), 24 bits, the rod sensor's range raised to 100 g) at 2 N, which puts
  the weakly excited modes at a per-line SNR of about 7-10 (:func:`modal_snr`).
- ``soft_sweep`` / ``soft_hammer``: the same tests with support 3 30 % softer in z.
- Bad input: ``narrow_sweep`` (a 2-10 Hz chirp) and ``noisy_sweep`` (sensors 1000 x noisier
  than the bundled ones, :data:`NOISY`).
- ``operating`` / ``short_operating`` (issue 25): the operating test (magnet lines plus the
  flow's random force, no force stream), 300 s / 120 s at 200 Hz.
- Dropped messages (issue 10): ``sweep_drops`` / ``hammer_drops`` are ``sweep`` / ``hammer``
  (same seeds, so the same noise) with 0.2 % of each stream's messages dropped at random,
  each stream its own; :func:`burst_log` makes bursts of a given length in one stream.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
import shutil
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

try:
    import fcntl
except ImportError:  # not POSIX: workers may simulate one log more than once (still atomic)
    fcntl = None

from hopperid.ingest import load_setup, write_log
from hopperid.ingest.setup import TestSetup
from hopperid.modal import mac
from hopperid.model import assemble, modal_analysis, read_model, set_parameters
from hopperid.model.response import decompose
from hopperid.model.spec import Model
from hopperid.experiment.identify import Identification, identify_logs
from hopperid.rig.drops import DropPattern
from hopperid.rig.simulate import RigOptions, simulate_test
from hopperid.rig.truth import Truth, truth_path, write_truth

ROOT = Path(__file__).resolve().parents[2]
#: Simulated logs kept between sessions (gitignored); ``HOPPERID_RIG_CACHE=off`` disables.
RIG_CACHE = ROOT / ".cache" / "rig-logs"
DATA = ROOT / "data"
MODEL_FILE = DATA / "models" / "scaled_hopper.toml"
SETUP_FILE = DATA / "setup.toml"

#: The true rig: every shared support and rod parameter differs from the model file.
TRUE = {"support.c_x": 33000.0, "support.c_y": 36500.0, "support.c_z": 84000.0,
        "support.b_x": 105.0, "support.b_y": 62.0, "support.b_z": 50.0,
        "rod.c": 4800.0, "rod.b": 1.5}
#: The shared parameters an update frees.
SHARED = tuple(TRUE)
#: The true rig with support 3 30 % softer in z.
SOFT = {**TRUE, "support.3.c_z": 0.7 * TRUE["support.c_z"]}
#: Low-noise sensors: noise density [m/s^2/sqrt(Hz)], ADC bits, rod sensor range [m/s^2].
QUIET = {"noise_density_m_s2_rt_hz": 100e-6, "bits": 24, "rod_full_scale_m_s2": 100 * 9.80665}
#: Very noisy sensors [m/s^2/sqrt(Hz)]: the coherence falls below 0.5 almost everywhere.
NOISY = {"noise_density_m_s2_rt_hz": 0.3}
#: Coordinates of the x-z plane (the magnet's plane): the hopper's x, z, pitch and the rod.
PLANE = ("x1", "z1", "theta_y1", "x2")


@dataclass(frozen=True)
class LogSpec:
    """One simulated test: ``simulate_test`` arguments and the setup it is logged with."""

    test: str
    seed: int
    true: Mapping[str, float]
    setup: str = "bundled"                       # a key of Campaign.setups
    duration_s: float = 60.0
    rate_hz: float = 200.0
    band_hz: tuple[float, float] = (2.0, 45.0)
    options: RigOptions = field(default_factory=RigOptions)
    drops: DropPattern = field(default_factory=DropPattern)


LOGS = {
    "sweep": LogSpec("chirp", 1, TRUE),
    # 10 impacts: with 5 (60 s) the heavily damped 14.6 Hz mode's frequency has a std of
    # 0.11 % at this noise, too wide for the 0.2 % acceptance (measured +0.27 % at seed 2)
    "hammer": LogSpec("hammer", 2, TRUE, duration_s=120.0, options=RigOptions(oversample=8)),
    "quiet_sweep": LogSpec("chirp", 1, TRUE, setup="quiet", options=RigOptions(amplitude_n=2.0)),
    "soft_sweep": LogSpec("chirp", 11, SOFT),
    "soft_hammer": LogSpec("hammer", 12, SOFT, options=RigOptions(oversample=8)),
    "narrow_sweep": LogSpec("chirp", 5, TRUE, band_hz=(2.0, 10.0)),
    "noisy_sweep": LogSpec("chirp", 6, TRUE, setup="noisy"),
}
# Issue 25: the machine running, accelerometers only: the magnet's lines at 7.96, 15.92 and
# 23.88 Hz and the flow's random force at the outlet (the rig's operating test).
LOGS |= {"operating": LogSpec("operating", 21, TRUE, duration_s=300.0),
         "short_operating": LogSpec("operating", 22, TRUE, duration_s=120.0)}
#: 0.2 % of the messages dropped at random, each stream its own (issue 10).
RANDOM_DROPS = DropPattern(fraction=0.002)
LOGS |= {f"{name}_drops": dataclasses.replace(LOGS[name], drops=RANDOM_DROPS)
         for name in ("sweep", "hammer")}
#: Burst places [s] per base log, one tuple per placement (empty: seeded random). The
#: sweep's first places are where the chirp crosses about 4, 13.7 and 24 Hz.
BURSTS_AT_S = {"sweep": ((2.2, 13.8, 25.2), (8.0, 19.5, 31.0)), "hammer": ((), (12.0, 47.0, 83.0))}


def burst_log(base: str, samples: int, topic: str, placement: int = 0) -> str:
    """Name of the log ``base`` (same seed and noise) with 3 bursts of ``samples``
    dropped messages in ``topic`` at :data:`BURSTS_AT_S` ``[base][placement]``
    (registered in :data:`LOGS` on first use)."""
    name = f"{base}_burst{samples}_{topic.strip('/').replace('/', '_')}_{placement}"
    LOGS.setdefault(name, dataclasses.replace(LOGS[base], drops=DropPattern(
        burst_samples=samples, bursts=3, topics=(topic,),
        burst_starts_s=BURSTS_AT_S[base][placement])))
    return name



def setup_text(sensors: slice = slice(None), noise_density_m_s2_rt_hz: float | None = None,
               bits: int | None = None, rod_full_scale_m_s2: float | None = None) -> str:
    """The bundled setup file as TOML text, its model path absolute, sensors optionally
    cut down (``sensors``) or given other noise, resolution and rod-sensor range."""
    doc = tomllib.loads(SETUP_FILE.read_text(encoding="utf-8"))
    doc["rig"]["model"] = str(MODEL_FILE)
    doc["sensor"] = doc["sensor"][sensors]
    for sensor in doc["sensor"]:
        if noise_density_m_s2_rt_hz is not None:
            sensor["noise_density_m_s2_rt_hz"] = noise_density_m_s2_rt_hz
        if bits is not None:
            sensor["bits"] = bits
        if rod_full_scale_m_s2 is not None and sensor["body"] == "rod":
            sensor["full_scale_m_s2"] = rod_full_scale_m_s2
    return tomli_w.dumps(doc)


def quiet_setup_text() -> str:
    """The low-noise setup (:data:`QUIET`)."""
    return setup_text(**QUIET)


def write_setup(path: Path, text: str) -> TestSetup:
    """Write a setup file and load it."""
    path.write_text(text, encoding="utf-8")
    return load_setup(path)


def simulate_log(spec: LogSpec, model: Model, setup: TestSetup, path: Path) -> Truth:
    """Simulate ``spec``, write the log (ROS 2 MCAP) and its truth sidecar; return the truth."""
    recording, truth = simulate_test(model, setup, spec.test, duration_s=spec.duration_s,
                                     rate_hz=spec.rate_hz, band_hz=spec.band_hz, seed=spec.seed,
                                     true_parameters=spec.true, options=spec.options,
                                     drops=spec.drops)
    write_log(recording, path, format="ros2")
    write_truth(truth, path)
    return truth


@functools.lru_cache(maxsize=1)
def rig_source_digest() -> str:
    """sha256 of what a simulated log depends on: the source of the rig, the model and the
    ingest writers (every ``*.py`` of hopperid/rig, hopperid/model, hopperid/ingest)."""
    digest = hashlib.sha256()
    for package in ("rig", "model", "ingest"):
        for path in sorted((ROOT / "hopperid" / package).glob("*.py")):
            digest.update(f"{package}/{path.name}".encode() + path.read_bytes())
    return digest.hexdigest()


def log_key(spec: LogSpec, model_text: str, setup_text_: str) -> str:
    """The on-disk cache key of one simulated log: rig source, model file, setup, spec.

    The checkout's own folder is left out of the setup's text (its ``[rig] model`` path is
    absolute, :func:`setup_text`; the simulation takes the model itself, keyed by its
    text), so that every clone and worktree finds the logs another one simulated."""
    parts = [rig_source_digest(), model_text, setup_text_.replace(ROOT.as_posix(), "<checkout>"),
             repr(spec)]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:32]


def cached_log(spec: LogSpec, model: Model, setup: TestSetup, path: Path, key: str) -> Truth:
    """:func:`simulate_log`, or a copy of the log simulated earlier with the same key."""
    if os.environ.get("HOPPERID_RIG_CACHE", "").lower() == "off":
        return simulate_log(spec, model, setup, path)
    entry = RIG_CACHE / key / path.name
    pickled = entry.with_suffix(".truth.pkl")

    def stored() -> bool:
        return entry.exists() and truth_path(entry).exists() and pickled.exists()

    if not stored():
        RIG_CACHE.mkdir(parents=True, exist_ok=True)
        # one simulation per key: the suite's workers (tests/conftest.py) may ask at once
        with open(RIG_CACHE / f"{key}.lock", "wb") as lock:
            if fcntl is not None:
                fcntl.flock(lock, fcntl.LOCK_EX)
            if not stored():
                _store(spec, model, setup, key, entry.name)
    shutil.copyfile(entry, path)
    shutil.copyfile(truth_path(entry), truth_path(path))
    return pickle.loads(pickled.read_bytes())


def _store(spec: LogSpec, model: Model, setup: TestSetup, key: str, name: str) -> None:
    """Simulate ``spec`` into the cache entry ``key`` (a folder renamed into place whole)."""
    tmp = RIG_CACHE / f"{key}.{os.getpid()}.tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    truth = simulate_log(spec, model, setup, tmp / name)
    # the Truth itself, not the sidecar: its parameter order matters to set_parameters
    # (a shared value, then one support's), and the sidecar's keys are sorted
    (tmp / Path(name).with_suffix(".truth.pkl").name).write_bytes(pickle.dumps(truth))
    try:
        tmp.rename(RIG_CACHE / key)  # atomic: whole entries only
    except OSError:  # another session stored it first
        shutil.rmtree(tmp, ignore_errors=True)


class Campaign:
    """Simulates each log of :data:`LOGS` once, on first use, into ``folder`` (from the
    on-disk cache :data:`RIG_CACHE` when the rig's source, model, setup and spec match)."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.model = read_model(MODEL_FILE)
        texts = {"bundled": setup_text(), "quiet": quiet_setup_text(),
                 "noisy": setup_text(**NOISY), "one_sensor": setup_text(sensors=slice(0, 1))}
        self.setups = {k: write_setup(self.setup_path(k), t) for k, t in texts.items()}
        self.texts = texts
        self.truths: dict[str, Truth] = {}

    def setup_path(self, name: str) -> Path:
        """Path of setup file ``name`` (a key of ``setups``)."""
        return self.folder / f"{name}_setup.toml"

    def log(self, name: str) -> Path:
        """Path of log ``name`` (simulated now if not yet)."""
        path = self.folder / f"{name}.mcap"
        if name not in self.truths:
            spec = LOGS[name]
            key = log_key(spec, MODEL_FILE.read_text(encoding="utf-8"), self.texts[spec.setup])
            self.truths[name] = cached_log(spec, self.model, self.setups[spec.setup], path, key)
        return path

    def truth(self, name: str) -> Truth:
        self.log(name)
        return self.truths[name]


def identify(campaign: Campaign, names: list[str], setup: str = "bundled") -> Identification:
    """identify_logs on the named logs, default settings (warnings kept in the result)."""
    logs = [campaign.log(n) for n in names]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return identify_logs(logs, campaign.setups[setup], campaign.model)


# ------------------------------------------------------------------ oracles from the truth

@dataclass(frozen=True)
class TrueModes:
    """Modes of the true rig, in the truth's order (ascending undamped frequency).

    ``frequency_hz`` and ``damping_ratio`` are the truth's (``|lambda| / 2 pi`` and
    ``-Re lambda / |lambda|``); ``shapes`` the true model's undamped shapes; ``in_plane``
    marks the modes moving in the x-z plane only (the magnet's plane).
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    in_plane: np.ndarray

    def nearest(self, frequency_hz: float, among: np.ndarray | None = None) -> int:
        """Index of the true mode nearest ``frequency_hz`` (among a mask of modes)."""
        mask = np.ones(len(self.frequency_hz), bool) if among is None else among
        distance = np.where(mask, np.abs(np.log(self.frequency_hz / frequency_hz)), np.inf)
        return int(np.argmin(distance))


def true_modes(model: Model, truth: Truth) -> TrueModes:
    """The truth's modes with the true model's shapes and the x-z plane flag."""
    modes = modal_analysis(assemble(set_parameters(model, truth.true_parameters)))
    rows = [modes.coordinates.index(c) for c in PLANE]
    in_plane = np.sum(modes.shapes[rows] ** 2, axis=0) / np.sum(modes.shapes ** 2, axis=0)
    return TrueModes(np.array(truth.frequency_hz), np.array(truth.damping_ratio),
                     modes.shapes, in_plane > 0.99)


def nominal_mode_of(model: Model, truth_shapes: np.ndarray, k: int) -> int:
    """The model-file mode that true mode ``k`` is (largest MAC of undamped shapes)."""
    nominal = modal_analysis(assemble(model)).shapes
    return int(np.argmax(mac(nominal, truth_shapes[:, [k]])[:, 0]))


def modal_snr(model: Model, truth: Truth, frf, measurement, k: int) -> float:
    """Per-line SNR of true mode ``k`` in a measured FRF: the mode's own contribution (its
    pole pair in the true model's accelerance) at the line nearest its frequency over the
    FRF's noise standard deviation ``sqrt(2 H_variance)``, on the best channel [-]."""
    lm = assemble(set_parameters(model, truth.true_parameters))
    dec = decompose(lm)
    n = len(lm.coordinates)
    f_k = truth.frequency_hz[k]
    i = int(np.argmin(np.abs(frf.frequency_hz - f_k)))
    omega = 2 * np.pi * frf.frequency_hz[i]
    lam = f_k * 2 * np.pi * (-truth.damping_ratio[k] + 1j * np.sqrt(1 - truth.damping_ratio[k] ** 2))
    pair = [int(np.argmin(np.abs(dec.poles - lam))), int(np.argmin(np.abs(dec.poles - np.conj(lam))))]
    modal_in = dec.left_m_inv[pair] @ measurement.input_vectors[:, 0]
    hq = dec.right[:n, pair] @ (modal_in / (1j * omega - dec.poles[pair]))
    sensors = measurement.sensors
    h = (-omega ** 2 * sensors.displacement + sensors.tilt) @ hq
    return float(np.max(np.abs(h) / np.sqrt(2 * frf.H_variance[:, 0, i])))


def operational_channels(*, seed: int, duration_s: float, rate_hz: float):
    """The operating test of the worn rig :data:`TRUE` at the four upper-corner
    accelerometers (s1..s4 as nodes 1..4, directions +X/+Y/+Z): ``(time_s, values[channel,
    sample] [m/s^2], dofs, truth)``. The log is simulated on the bundled setup once and
    kept in :data:`RIG_CACHE`, as the campaign's logs are."""
    import tempfile

    from hopperid.exchange.read import Dof
    from hopperid.ingest import read_log

    spec = LogSpec("operating", seed, TRUE, duration_s=duration_s, rate_hz=rate_hz)
    setup = load_setup(SETUP_FILE)
    key = log_key(spec, MODEL_FILE.read_text(encoding="utf-8"), SETUP_FILE.read_text(encoding="utf-8"))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "operating.mcap"
        truth = cached_log(spec, read_model(MODEL_FILE), setup, path, key)
        recording = read_log(path)
    rows, dofs = [], []
    for node, sensor in enumerate(setup.sensors[:4], start=1):
        stream = next(s for s in recording.streams if s.topic == sensor.topic)
        for k, fieldname in enumerate(sensor.fields):
            rows.append(stream.values[stream.channels.index(fieldname)])
            dofs.append(Dof(node, k + 1))
    return np.arange(rows[0].size) / rate_hz, np.array(rows), dofs, truth


def write_operational_uff(path: Path, channels, *, binary: bool = True) -> Path:
    """An output-only universal file of :func:`operational_channels`: datasets 58b (58 when
    not ``binary``) of time responses in m/s^2 and a dataset 164 (SI), written by
    :func:`hopperid.exchange.write.time_datasets` through pyuff."""
    from hopperid.exchange.write import time_datasets, units_dataset, write_uff

    t, values, dofs, _ = channels
    return write_uff(path, [units_dataset(), *time_datasets(t, values, dofs,
                                                            description="virtual rig",
                                                            binary=binary)])
