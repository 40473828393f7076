"""The virtual rig: simulate a lab test of the hopper on its model and log it as the DAQ would.

:func:`simulate_test` runs one test (``"chirp"``, ``"stepped-sine"``, ``"random"``,
``"hammer"`` or ``"operating"``) on the *true* model (the model file with ``true_parameters`` set) and
returns the :class:`~hopperid.ingest.Recording` the lab's logger would have written with
the :class:`~hopperid.rig.truth.Truth` behind it.

How
---
1. The excitation signal is built on a grid ``oversample`` x the output rate
   (:mod:`hopperid.rig.signals`), from ``delay`` fast samples before the first stamp to
   ``delay`` after the last (the decimation filter's half length, see
   :mod:`hopperid.rig.sensors`); the rig is at rest, unforced, before ``t = 0``.
2. :func:`hopperid.model.simulate` (exact for forces linear between fast samples) gives
   ``q, q', q''``. Accelerometers read specific force
   (:func:`hopperid.model.sensors.specific_force`: at rest an upright z reads +g, plus the
   gravity projection under small rotations); the Imu ``angular_velocity`` is the body's
   angular velocity, both in the sensor axes of the setup.
3. The electromagnet (a setup excitation with ``dof``) is a generalized force on that
   coordinate (the force between hopper and rod along x: the paper's eq. 20); the hammer
   (an excitation with ``body`` + ``point_m``) a force along ``hammer_direction`` at the
   point. The force topics log the applied force through the same DAQ chain as the
   accelerometers (noise, anti-alias filter, decimation, quantization).
4. Every stream goes through the DAQ chain; drops and clock offsets come last.

Signals, their defaults and the quiet tail
------------------------------------------
- chirp: ``f0 -> f1`` (``band_hz``) over ``duration_s - tail``, then a quiet tail of
  :func:`decay_time_s` (the slowest mode decays to ``decay_level``, 1e-3 = -60 dB).
- stepped-sine: ``n_steps`` log-spaced steps, each a settle part then ``measure_cycles``.
- random: band-limited Gaussian of RMS ``amplitude_n`` (seeded).
- hammer: pulses of ``pulse_s`` every ``max(decay time, 2 s)``, the first at 1 s, the
  last a full decay time before the end of the record, peaks
  ``impact_peak_n`` +-10 % (seeded), along ``hammer_direction``, by default the oblique
  (0.6, 0.5, -0.62) / norm that excites all 7 modes of the scaled hopper from the
  setup's hammer point.
- operating: the machine running, no shaker and no force sensor: the magnet's lines at the
  operating frequency (``operating_hz``, default the model file's excitation frequency)
  and its multiples (``harmonic_amplitudes_n``, random phases), plus the flowing
  fertilizer's broadband random force (``flow_rms_n`` per axis, independent along x, y, z,
  Gaussian from ``band_hz[0]`` up to the DAQ's passband, 0.4 x ``rate_hz``) at the outlet (``outlet_m`` on the first body); only the
  accelerometers are logged.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from hopperid.errors import SetupFileError
from hopperid.ingest.recording import IMU, KNOWN_CHANNELS, WRENCH, Recording, Stream, make_stream
from hopperid.ingest.setup import Excitation, Sensor, TestSetup, check_positions
from hopperid.model import assemble, build_chain, get_parameter, modal_analysis, set_parameters, simulate
from hopperid.model.kinematics import Chain, angular_jacobian, point_jacobian
from hopperid.model.lagrange import LinearModel
from hopperid.model.response import decompose, signed_axis
from hopperid.model.sensors import accelerometer_map, specific_force
from hopperid.model.spec import Model, model_extent_m
from hopperid.rig import signals
from hopperid.rig.drops import DropPattern, pattern_indices
from hopperid.rig.sensors import ACCELEROMETER, FORCE, GYRO, NOISELESS, AntiAlias, ChannelSpec, \
    LabFaults, add_noise, anti_alias_filter, decimate, fast_sample_count, \
    fractional_delay, panel_filter, quantize, stamps_ns
from hopperid.rig.truth import StreamTruth, Truth
from hopperid.settings import DEFAULT_BAND_HZ

TESTS = ("chirp", "stepped-sine", "random", "hammer", "operating")
#: Most steps of the simulation grid (duration x rate x oversample): a bound on the memory
#: a mistyped rate may claim (``--rate-hz 1e9`` asked for 149 GiB).
MAX_SIMULATION_STEPS = 5e6
#: Bytes the simulation holds per step of its grid (state, responses, streams), rounded up:
#: measured, 30 s at 10 kHz (1.1e6 steps) peaked 0.95 GB above 30 s at 1 kHz.
BYTES_PER_STEP = 900
#: Stamp of the first sample [ns] (2023-11-14 22:13:20 UTC): fixed, so output is reproducible.
START_NS = 1_700_000_000_000_000_000
_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class RigOptions:
    """Settings of the rig beyond the test's rate, duration, band and seed.

    Attributes
    ----------
    oversample : int
        Fast samples per output sample.
    attenuation_db : float
        Stopband attenuation of the decimation filter [dB].
    amplitude_n : float or None
        Magnet force amplitude [N] (chirp, stepped sine) or RMS (random); None: 0.5 N
        (random: 0.25 N RMS), which keeps the scaled hopper's rod accelerometer within
        +-16 g at the rod's resonance (about 215 m/s^2 per N there).
    chirp_method : {"linear", "log"}
    taper_s : float
        Half-cosine ramps at both ends of a chirp [s].
    decay_level : float
        Amplitude fraction the slowest mode must decay to in a quiet tail or between impacts.
    n_steps, measure_cycles : int
        Stepped sine: number of steps and whole cycles measured per step.
    pulse_s : float
        Hammer pulse length [s].
    pulse_shape : {"half-sine", "haversine"}
    impact_peak_n : float
        Nominal hammer peak force [N].
    hammer_direction : tuple of 3 float
        Direction of the hammer force in the hopper frame (normalised).
    accelerometer : ChannelSpec or None
        None: each sensor's setup keys (full_scale_m_s2, noise_density_m_s2_rt_hz, bits),
        the rest from :data:`~hopperid.rig.sensors.ACCELEROMETER`.
    gyro, force : ChannelSpec
    ideal : bool
        No noise, no quantization, no clipping anywhere (the filter stays).
    start_ns : int
        Stamp of the first sample [ns].
    faults : LabFaults
        Mounting offsets, sensitivity errors, DAQ delays and a panel resonance of the
        sensors (:class:`~hopperid.rig.sensors.LabFaults`; none by default).
    operating_hz : float or None
        Operating test: the magnet's frequency [Hz]; None: the model file's first
        excitation with a ``frequency_hz``.
    harmonic_amplitudes_n : tuple of float
        Operating test: amplitudes [N] of the magnet's lines at 1, 2, 3, ... x
        ``operating_hz``.
    flow_rms_n : float
        Operating test: RMS [N] of the flow's random force along each axis.
    outlet_m : tuple of 3 float
        Operating test: where the flow's force acts on the first body [m].
    """

    oversample: int = 4
    attenuation_db: float = 100.0
    amplitude_n: float | None = None
    chirp_method: str = "linear"
    taper_s: float = 0.1
    decay_level: float = 1e-3
    n_steps: int = 12
    measure_cycles: int = 10
    pulse_s: float = 0.003
    pulse_shape: str = "half-sine"
    impact_peak_n: float = 200.0
    hammer_direction: tuple[float, float, float] = (0.6, 0.5, -0.62)
    accelerometer: ChannelSpec | None = None
    gyro: ChannelSpec = GYRO
    force: ChannelSpec = FORCE
    ideal: bool = False
    start_ns: int = START_NS
    faults: LabFaults = field(default_factory=LabFaults)
    operating_hz: float | None = None
    harmonic_amplitudes_n: tuple[float, ...] = (0.5, 0.25, 0.125)
    flow_rms_n: float = 2.0
    outlet_m: tuple[float, float, float] = (0.08, 0.06, -0.25)


@dataclass(frozen=True)
class _Drive:
    """The excitation on the fast grid: generalized forces and what the force topic logs."""

    excitation: Excitation
    force: np.ndarray          # (n_in, n_fast) [N]
    inputs: np.ndarray         # (n, n_in) generalized-force vectors
    logged: np.ndarray         # (n_fields, n_fast) [N]
    info: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------ small pure helpers

def decay_time_s(model: Model, level: float = 1e-3) -> float:
    """Time [s] for the slowest-decaying mode of ``model`` to fall to ``level`` of its amplitude.

    Parameters
    ----------
    model : Model
        The simulated model.
    level : float
        Fraction of the initial amplitude left [-].
    """
    poles = decompose(assemble(model)).poles
    return float(np.log(1.0 / level) / np.min(-poles.real))


def _axis_rows(rows3: np.ndarray, axes: tuple[str, ...]) -> np.ndarray:
    """Rows of a (3, n) map along signed hopper axes."""
    out = []
    for axis in axes:
        sign, k = signed_axis(axis)
        out.append(sign * rows3[k])
    return np.array(out)


def _check_topics(setup: TestSetup, test: str, excitation: str | None,
                  offsets: Mapping[str, float], drops: DropPattern | None) -> None:
    """Raise ``ValueError`` for a clock offset or a drop on a topic the test does not log."""
    logged = [s.topic for s in setup.sensors] + [_pick_excitation(setup, test, excitation).topic]
    for what, topics in (("clock offset", offsets), ("drop topic", drops.topics if drops else ())):
        unknown = [t for t in topics if t not in logged]
        if unknown:
            raise ValueError(f"{what} on {', '.join(map(repr, unknown))}: the {test} test logs "
                             f"no such topic (it logs {', '.join(logged)})")


def _pick_excitation(setup: TestSetup, test: str, name: str | None) -> Excitation:
    want_point = test == "hammer"
    for exc in setup.excitations:
        if (name is None and bool(exc.body) == want_point) or exc.name == name:
            return exc
    kind = "a point force (body + point_m)" if want_point else "a force on a dof"
    raise SetupFileError(f"{setup.path}: no excitation {name!r}" if name else
                         f"{setup.path}: the {test} test needs an [[excitation]] with {kind}")


def _true_model(model: Model, true_parameters: Mapping[str, float]) -> tuple[Model, dict[str, float]]:
    nominal = {k: get_parameter(model, k) for k in true_parameters}
    return set_parameters(model, true_parameters), nominal


# ------------------------------------------------------------------ the excitation

#: 3-tap FIR taking samples of a force to its first-order-hold interpolant's band-limited
#: samples: ``(10 + 2 cos(w h)) / 12 = sinc^2(f h) + O((w h)^4)``.
_FOH_TAPS = np.array([1.0, 10.0, 1.0]) / 12.0


def foh_measured(force: np.ndarray) -> np.ndarray:
    """What a force sensor measures of a force applied as the linear interpolant of ``force``.

    The model's simulation applies the force linear between fast samples; that piecewise-
    linear signal's spectrum is the samples' times ``sinc^2(f h)`` (0.5 % down at 0.04 x the
    fast rate). A DAQ samples the continuous force band-limited, so the logged force is the
    samples through :data:`_FOH_TAPS` (``force[channel, fast_sample]``, zero outside). The
    accelerometers' direct term ``D M^-1 Q u`` (the mass line) gets the same treatment
    (:func:`_imu_fast`); their other terms are smooth and sampled exactly. The FRF of the
    logged responses to the logged force is then the model's to ``O((omega h)^3)``.
    """
    f = np.atleast_2d(force)
    padded = np.pad(f, ((0, 0), (1, 1)))
    return _FOH_TAPS[0] * (padded[:, :-2] + padded[:, 2:]) + _FOH_TAPS[1] * padded[:, 1:-1]


def _magnet_drive(exc: Excitation, coordinates: tuple[str, ...], force: np.ndarray,
                  info: dict[str, Any]) -> _Drive:
    if exc.dof not in coordinates:
        raise SetupFileError(f"excitation {exc.name!r}: dof {exc.dof!r} is not a model coordinate "
                             f"({', '.join(coordinates)})")
    if len(exc.fields) != 1:
        raise SetupFileError(f"excitation {exc.name!r}: a dof force logs one field, got {list(exc.fields)}")
    inputs = np.eye(len(coordinates))[:, [coordinates.index(exc.dof)]]
    return _Drive(exc, force[None], inputs, foh_measured(force), {**info, "generalized_force": inputs[:, 0]})


def _hammer_drive(exc: Excitation, chain: Chain, force: np.ndarray, direction: np.ndarray,
                  info: dict[str, Any]) -> _Drive:
    norm = np.linalg.norm(direction)
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f"hammer direction {np.asarray(direction).tolist()} must be a finite, "
                         "non-zero vector")
    unit = np.asarray(direction, float) / norm
    field_axes = _axis_rows(np.eye(3), exc.axes)           # (n_fields, 3)
    if np.linalg.norm(unit - field_axes.T @ np.linalg.lstsq(field_axes.T, unit, rcond=None)[0]) > 1e-9:
        raise SetupFileError(f"excitation {exc.name!r}: hammer direction {unit.round(3).tolist()} is not "
                             f"measured by its fields along {list(exc.axes)}")
    q = point_jacobian(chain, exc.body, np.asarray(exc.point_m)).T @ unit
    logged = (field_axes @ unit)[:, None] * foh_measured(force)
    return _Drive(exc, force[None], q[:, None], logged,
                  {**info, "direction": unit, "generalized_force": q})


def _signal(test: str, t: np.ndarray, fast_hz: float, duration_s: float, band_hz: tuple[float, float],
            tail_s: float, opt: RigOptions, rng: np.random.Generator) -> tuple[np.ndarray, dict[str, Any]]:
    amp = (0.25 if test == "random" else 0.5) if opt.amplitude_n is None else opt.amplitude_n
    if test == "chirp":
        sweep = duration_s - tail_s
        if sweep <= 2 * opt.taper_s:
            raise ValueError(f"duration_s={duration_s:g} leaves no sweep before the {tail_s:.1f} s quiet tail")
        f = signals.chirp_force(t, band_hz[0], band_hz[1], sweep, amp, opt.chirp_method, opt.taper_s)
        return f, {"band_hz": band_hz, "sweep_s": sweep, "tail_s": tail_s, "amplitude_n": amp,
                   "method": opt.chirp_method, "taper_s": opt.taper_s}
    if test == "stepped-sine":
        sched = signals.stepped_sine_schedule(band_hz, duration_s, opt.n_steps, opt.measure_cycles)
        return signals.stepped_sine_force(t, sched, amp), {"amplitude_n": amp, **asdict(sched)}
    if test == "random":
        f = np.zeros_like(t)
        inside = (t >= 0) & (t <= duration_s)
        f[inside] = signals.random_force(int(inside.sum()), fast_hz, band_hz, amp, rng)
        return f, {"band_hz": band_hz, "rms_n": amp}
    spacing = max(tail_s, 2.0)
    onsets = np.arange(1.0, duration_s - spacing + 1e-9, spacing)
    if onsets.size == 0:
        raise ValueError(f"duration_s={duration_s:g} holds no impact: each needs 1 s before the "
                         f"first and {spacing:.1f} s to decay")
    peaks = opt.impact_peak_n * rng.uniform(0.9, 1.1, size=onsets.size)
    return (signals.impact_force(t, onsets, peaks, opt.pulse_s, opt.pulse_shape),
            {"onsets_s": onsets, "peaks_n": peaks, "pulse_s": opt.pulse_s, "shape": opt.pulse_shape,
             "spacing_s": spacing})


# ------------------------------------------------------------------ sensors and streams

def _accel_spec(sensor: Sensor, opt: RigOptions) -> ChannelSpec:
    if opt.ideal:
        return NOISELESS
    if opt.accelerometer is not None:
        return opt.accelerometer
    base = ACCELEROMETER
    fs = sensor.full_scale_m_s2 if np.isfinite(sensor.full_scale_m_s2) else base.full_scale
    nd = sensor.noise_density_m_s2_rt_hz
    return ChannelSpec(nd if np.isfinite(nd) else base.noise_density, fs, sensor.bits or base.bits)


def _imu_layout(sensor: Sensor) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Channels and units of a sensor's Imu stream: its 3 accelerometer fields, then gyro."""
    gyro = tuple(f"angular_velocity.{a}" for a in _AXES)
    clash = set(sensor.fields) & set(gyro)
    allowed = {c for c, _ in KNOWN_CHANNELS[IMU]}
    if clash or not set(sensor.fields) <= allowed:
        raise SetupFileError(f"sensor {sensor.name!r}: fields {list(sensor.fields)} must be Imu "
                             "linear_acceleration channels")
    return tuple(sensor.fields) + gyro, ("m/s^2",) * 3 + ("rad/s",) * 3


def _imu_fast(sensor: Sensor, chain: Chain, gravity: float, motion: tuple[np.ndarray, ...],
              faults: LabFaults, fast_hz: float) -> np.ndarray:
    """Specific force and angular velocity on the fast grid, ``(6, n_fast)``, as the faulty
    sensor reads them (mounting offset, panel, sensitivity, delay; see :class:`LabFaults`).

    ``motion`` is ``(q, q', q'' + direct)``, ``direct[n, n_fast] = M^-1 Q (T u - u)``: the
    band-limiting of the force's first-order hold on the accelerometers' direct term (see
    :func:`foh_measured`).
    """
    if sensor.body not in chain.body_names:
        raise SetupFileError(f"sensor {sensor.name!r}: body {sensor.body!r} is not in the model "
                             f"({', '.join(chain.body_names)})")
    q, qd, qdd = motion
    where = np.add(sensor.position_m, faults.position_offsets_m.get(sensor.name, (0.0, 0.0, 0.0)))
    amap = accelerometer_map(chain, sensor.body, where, sensor.axes, gravity)
    gyro = _axis_rows(angular_jacobian(chain, sensor.body), sensor.axes)
    out = np.empty((6, q.shape[1]))
    out[:3] = specific_force(amap, q, qdd)
    out[:3] -= amap.rest_m_s2[:, None]                     # the dynamic part
    names = [f"{sensor.name}.{'xyz'[k]}" for k in range(3)]
    if faults.panel is not None and faults.panel.channel in names:
        k = names.index(faults.panel.channel)
        out[k] = panel_filter(out[k], faults.panel, fast_hz)
    np.matmul(gyro, qd, out=out[3:])
    if faults.delays_s.get(sensor.name, 0.0):
        out = fractional_delay(out, faults.delays_s[sensor.name], fast_hz)
    out[:3] += amap.rest_m_s2[:, None]
    out[:3] *= np.array([faults.sensitivity.get(n, 1.0) for n in names])[:, None]
    return out


def _acquire(topic: str, kind: str, mtype: str, channels: tuple[str, ...], units: tuple[str, ...],
             fast: np.ndarray, specs: list[ChannelSpec], ctx: dict[str, Any]) -> tuple[Stream, StreamTruth]:
    """Run one stream through noise, filter, decimation, quantization, drops and offsets."""
    aa: AntiAlias = ctx["aa"]
    noisy = add_noise(fast, np.array([s.noise_density for s in specs]), ctx["fast_hz"], ctx["noise_rng"])
    out = decimate(noisy, aa, ctx["n_out"])
    fs = np.array([s.full_scale for s in specs])
    out = quantize(out, fs, np.array([s.bits for s in specs]))
    offset = float(ctx["offsets"].get(topic, 0.0))
    drops = pattern_indices(ctx["drops"], topic, ctx["n_out"], ctx["rate_hz"], ctx["drop_rng"])
    keep = np.ones(ctx["n_out"], bool)
    keep[drops] = False
    stamps = stamps_ns(ctx["n_out"], ctx["rate_hz"], ctx["start_ns"], offset)
    declared = [s.full_scale if s.bits else np.nan for s in specs]
    stream = make_stream(topic, mtype, "ros2", stamps[keep], channels, units, out[:, keep],
                         "hopperid.rig", declared)
    info = tuple({"name": c, "unit": u, "noise_density": s.noise_density, "full_scale": s.full_scale,
                  "bits": s.bits, "lsb": s.lsb, "clipped": int(np.sum(np.abs(out[k]) >= s.full_scale))
                  if s.bits else 0} for k, (c, u, s) in enumerate(zip(channels, units, specs)))
    return stream, StreamTruth(topic, kind, tuple(int(i) for i in drops), offset, info)


# ------------------------------------------------------------------ orchestration

def _check_test(test: str, duration_s: float, rate_hz: float, band_hz: tuple[float, float],
                oversample: int) -> None:
    if test not in TESTS:
        raise ValueError(f"{test=} must be one of {', '.join(TESTS)}")
    if not (duration_s > 0 and rate_hz > 0):
        raise ValueError(f"{duration_s=} and {rate_hz=} must be > 0")
    steps = duration_s * rate_hz * oversample
    if steps > MAX_SIMULATION_STEPS:
        raise ValueError(
            f"{duration_s=:g} at {rate_hz=:g} with oversample={oversample} is {steps:.3g} "
            f"simulation steps; at most {MAX_SIMULATION_STEPS:.0e} (about "
            f"{MAX_SIMULATION_STEPS * BYTES_PER_STEP / 2**30:.0f} GiB): shorten the test or "
            "lower the rate")
    if test != "hammer" and not 0 < band_hz[0] < band_hz[1] <= 0.4 * rate_hz:
        raise ValueError(f"band_hz={band_hz} must be increasing, positive and within the "
                         f"anti-alias passband (<= 0.4 x rate_hz = {0.4 * rate_hz:g} Hz)")


def operating_frequency_hz(model: Model, opt: RigOptions = RigOptions()) -> float:
    """The operating frequency [Hz] of the operating test: ``opt.operating_hz``, else the
    model file's first excitation with a ``frequency_hz``.

    Parameters
    ----------
    model : Model
        The simulated model.
    opt : RigOptions
        The rig options.
    """
    if opt.operating_hz is not None:
        return float(opt.operating_hz)
    for exc in model.excitations:
        if exc.frequency_hz > 0:
            return float(exc.frequency_hz)
    raise ValueError(f"{model.source}: the operating test needs an operating frequency: give "
                     "operating_hz (--operating-hz) or an [[excitation]] frequency_hz")


def _operating_drive(exc: Excitation, chain: Chain, model: Model, t: np.ndarray,
                     ctx: dict[str, Any], opt: RigOptions) -> _Drive:
    """The magnet's lines on its dof and the flow's random force at the outlet; no force log."""
    f0 = operating_frequency_hz(model, opt)
    magnet = signals.harmonic_force(t, f0, opt.harmonic_amplitudes_n, ctx["excitation_rng"])
    inside = (t >= 0) & (t <= ctx["duration_s"])
    band = (ctx["band_hz"][0], 0.4 * ctx["rate_hz"])      # broadband: up to the DAQ passband
    flow = np.zeros((3, t.size))
    for k in range(3):
        flow[k, inside] = signals.random_force(int(inside.sum()), ctx["fast_hz"], band,
                                               opt.flow_rms_n, ctx["excitation_rng"])
    on_dof = _magnet_drive(exc, chain.coordinates, magnet, {})
    outlet = point_jacobian(chain, model.bodies[0].name, np.asarray(opt.outlet_m)).T   # (n, 3)
    info = {"name": exc.name, "operating_hz": f0,
            "harmonics_hz": [(k + 1) * f0 for k in range(len(opt.harmonic_amplitudes_n))],
            "harmonic_amplitudes_n": list(opt.harmonic_amplitudes_n), "flow_rms_n": opt.flow_rms_n,
            "flow_band_hz": band, "outlet_m": list(opt.outlet_m),
            "generalized_force": on_dof.inputs[:, 0]}
    return _Drive(exc, np.vstack([magnet[None], flow]), np.column_stack([on_dof.inputs, outlet]),
                  np.zeros((0, t.size)), info)


def _drive(test: str, setup: TestSetup, excitation: str | None, chain: Chain, model: Model,
           t: np.ndarray, ctx: dict[str, Any], opt: RigOptions) -> _Drive:
    if test == "operating":
        return _operating_drive(_pick_excitation(setup, "chirp", excitation), chain, model, t,
                                ctx, opt)
    exc = _pick_excitation(setup, test, excitation)
    tail = decay_time_s(model, opt.decay_level)
    force, info = _signal(test, t, ctx["fast_hz"], ctx["duration_s"], ctx["band_hz"], tail, opt,
                          ctx["excitation_rng"])
    info = {"name": exc.name, "topic": exc.topic, "fields": list(exc.fields), **info}
    if exc.dof:
        return _magnet_drive(exc, chain.coordinates, force, info)
    if test != "hammer":
        raise SetupFileError(f"excitation {exc.name!r} is a point force; the {test} test drives a dof")
    return _hammer_drive(exc, chain, force, np.asarray(opt.hammer_direction), info)


def _context(duration_s: float, rate_hz: float, band_hz: tuple[float, float], seed: int,
             drops: DropPattern, offsets: Mapping[str, float], opt: RigOptions) -> dict[str, Any]:
    aa = anti_alias_filter(opt.oversample, opt.attenuation_db)
    excitation_seq, noise_seq, drop_seq = np.random.SeedSequence(seed).spawn(3)
    n_out = int(round(duration_s * rate_hz))
    return {"aa": aa, "n_out": n_out, "rate_hz": rate_hz, "fast_hz": rate_hz * opt.oversample,
            "duration_s": duration_s, "band_hz": tuple(band_hz), "drops": drops,
            "offsets": dict(offsets), "start_ns": opt.start_ns,
            "excitation_rng": np.random.default_rng(excitation_seq),
            "noise_rng": np.random.default_rng(noise_seq), "drop_rng": np.random.default_rng(drop_seq)}


def _streams(setup: TestSetup, drive: _Drive, lm: LinearModel, chain: Chain, model: Model, resp,
             ctx: dict[str, Any], opt: RigOptions) -> tuple[list[Stream], list[StreamTruth]]:
    streams, truths = [], []
    direct = np.linalg.solve(lm.M, drive.inputs) @ (foh_measured(drive.force) - drive.force)
    # contiguous once for every sensor's products (resp's q and q' are views of complex parts)
    motion = (np.ascontiguousarray(resp.q), np.ascontiguousarray(resp.qd), resp.qdd + direct)
    for sensor in setup.sensors:
        channels, units = _imu_layout(sensor)
        fast = _imu_fast(sensor, chain, model.gravity_m_s2, motion, opt.faults, ctx["fast_hz"])
        specs = [_accel_spec(sensor, opt)] * 3 + [NOISELESS if opt.ideal else opt.gyro] * 3
        s, tr = _acquire(sensor.topic, "imu", IMU, channels, units, fast, specs, ctx)
        streams.append(s)
        truths.append(tr)
    exc = drive.excitation
    if drive.logged.shape[0] == 0:       # the operating test: accelerometers only
        return streams, truths
    specs = [NOISELESS if opt.ideal else opt.force] * len(exc.fields)
    s, tr = _acquire(exc.topic, "force", WRENCH, tuple(exc.fields), ("N",) * len(exc.fields),
                     drive.logged, specs, ctx)
    return streams + [s], truths + [tr]


def simulate_test(model: Model, setup: TestSetup, test: str = "chirp", *, duration_s: float = 60.0,
                  rate_hz: float = 1000.0, band_hz: tuple[float, float] = DEFAULT_BAND_HZ, seed: int = 0,
                  true_parameters: Mapping[str, float] | None = None, drop_fraction: float = 0.0,
                  clock_offsets_s: Mapping[str, float] | None = None, excitation: str | None = None,
                  options: RigOptions = RigOptions(), drops: DropPattern | None = None
                  ) -> tuple[Recording, Truth]:
    """Simulate one lab test on the true model and log it through the virtual DAQ.

    Parameters
    ----------
    model : Model
        The nominal model (e.g. the model file).
    setup : TestSetup
        Sensors (Imu topics) and excitations (force topics) of the rig.
    test : {"chirp", "stepped-sine", "random", "hammer", "operating"}
    duration_s : float
        Record length [s]; ``round(duration_s * rate_hz)`` samples per stream.
    rate_hz : float
        Output sample rate [Hz].
    band_hz : (float, float)
        Excited band [Hz] (chirp f0 -> f1, stepped sine, random and the operating test's
        flow); ignored by hammer.
    seed : int
        Seeds the random signal, the impact peaks, the noise and the drops.
    true_parameters : mapping of str -> float, optional
        Parameters of the true rig that differ from ``model`` (names of
        :func:`hopperid.model.parameter_names`, SI units), e.g. ``{"rod.b": 1.5}``.
    drop_fraction : float
        Fraction of each stream's messages dropped (interior ones, seeded); shorthand for
        ``drops=DropPattern(fraction=drop_fraction)``.
    clock_offsets_s : mapping of topic -> float, optional
        Constant offset added to a stream's stamps [s].
    excitation : str, optional
        Setup excitation to drive; default the first dof force (hammer: point force).
    options : RigOptions
    drops : DropPattern, optional
        Random drops and bursts, all streams or some (:mod:`hopperid.rig.drops`); the
        truth records the pattern and every dropped index.

    Returns
    -------
    Recording
        One Imu stream per setup sensor and the excitation's WrenchStamped stream (none
        in the operating test), raw values (accelerometers: specific force), checks with the declared full scales.
    Truth
    """
    band_hz = (float(band_hz[0]), float(band_hz[1]))
    _check_test(test, duration_s, rate_hz, band_hz, options.oversample)
    _check_topics(setup, test, excitation, clock_offsets_s or {}, drops)
    check_positions(setup, *model_extent_m(model))
    true_parameters = dict(true_parameters or {})
    true_model, nominal = _true_model(model, true_parameters)
    lm, chain = assemble(true_model), build_chain(true_model)
    if drops is not None and drop_fraction:
        raise ValueError("give drop_fraction or drops, not both")
    drops = drops if drops is not None else DropPattern(fraction=drop_fraction)
    ctx = _context(duration_s, rate_hz, band_hz, seed, drops, clock_offsets_s or {}, options)
    aa = ctx["aa"]
    t = (np.arange(fast_sample_count(ctx["n_out"], aa)) - aa.delay) / ctx["fast_hz"]
    drive = _drive(test, setup, excitation, chain, true_model, t, ctx, options)
    resp = simulate(lm, t, drive.force, drive.inputs)
    streams, truths = _streams(setup, drive, lm, chain, true_model, resp, ctx, options)
    settings = {"duration_s": duration_s, "rate_hz": rate_hz, "band_hz": band_hz,
                "drop_fraction": drops.fraction, "drops": asdict(drops), "samples": ctx["n_out"],
                "options": _plain_options(options), "anti_alias": {
                    "taps": int(aa.taps.size), "delay_fast_samples": aa.delay,
                    "passband_hz": 0.4 * rate_hz, "stopband_hz": 0.5 * rate_hz,
                    "attenuation_db": options.attenuation_db}}
    modes = modal_analysis(lm)
    truth = Truth(test, int(seed), model.source, str(setup.path), true_parameters, nominal,
                  tuple(float(f) for f in modes.frequency_hz), tuple(float(z) for z in modes.damping_ratio),
                  settings, drive.info, tuple(truths), options.start_ns,
                  asdict(options.faults) if options.faults.any else {})
    return _recording(streams, truth), truth


def _plain_options(options: RigOptions) -> dict[str, Any]:
    return {k: (asdict(v) if isinstance(v, (ChannelSpec, LabFaults)) else v)
            for k, v in vars(options).items()}


def _recording(streams: list[Stream], truth: Truth) -> Recording:
    dropped = {s.topic: s.dropped for s in truth.streams if s.dropped}
    history = (f"simulated by hopperid.rig: {truth.test} test, {truth.settings['duration_s']:g} s at "
               f"{truth.settings['rate_hz']:g} Hz, seed {truth.seed}, model {truth.model_source}, "
               f"setup {truth.setup_source}",
               f"true parameters: {truth.true_parameters or 'as the model file'}",
               f"dropped messages: {dropped or 'none'}; clock offsets [s]: "
               f"{ {s.topic: s.clock_offset_s for s in truth.streams if s.clock_offset_s} or 'none'}")
    warnings = tuple(w for s in streams for w in s.checks.warnings)
    return Recording(sources=("hopperid.rig",), streams=tuple(streams), warnings=warnings,
                     history=history)


def with_ideal(options: RigOptions = RigOptions()) -> RigOptions:
    """``options`` with noise, quantization and clipping switched off.

    Parameters
    ----------
    options : RigOptions
        The rig options to copy.
    """
    return replace(options, ideal=True)
