"""From a recording and its test setup to aligned input/output arrays and sensor models.

This is the seam between ingest and the later stages: it picks the setup's channels out
of a :class:`~hopperid.ingest.Recording`, checks that they share one time base (or puts
them on one, explicitly and recorded), and pairs them with the model-side maps that
predict them (accelerometer maps, generalized-force vectors of the excitations).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import SetupFileError, StreamError
from hopperid.ingest import Recording, TestSetup, channel_means, full_scales, get_stream, \
    to_common_time_base
from hopperid.ingest.recording import recheck
from hopperid.ingest.setup import Excitation as SetupExcitation
from hopperid.ingest.setup import check_positions
from hopperid.model import Model
from hopperid.model.kinematics import Chain
from hopperid.model.lagrange import generalized_force
from hopperid.model.response import signed_axis
from hopperid.model.sensors import AccelerometerMap, accelerometer_map, stack_maps
from hopperid.model.spec import model_extent_m
from hopperid.measurement.checks import check_finite, gravity_unit_warnings, match_force_rate
from hopperid.settings import TIME_BASES


@dataclass(frozen=True)
class Measurement:
    """One test's signals on one time base, with the model maps that predict them.

    Attributes
    ----------
    sources : tuple of str
        Log files.
    sample_rate_hz : float
    time_s : ndarray, shape (n_t,)
        Common sample times [s].
    inputs : ndarray, shape (n_in, n_t)
        Reference forces [N].
    input_names : tuple of str
        e.g. ``("magnet",)`` or ``("hammer",)``.
    input_vectors : ndarray, shape (n_dof, n_in)
        Generalized force of 1 N of each reference.
    outputs : ndarray, shape (n_channels, n_t)
        Accelerometer channels with their means removed [m/s^2].
    channel_names : tuple of str
        ``"<sensor>.<x|y|z>"`` in sensor axes.
    sensors : AccelerometerMap
        Model map of every channel.
    history : tuple of str
        What was done to the data (mean removal, time base, force direction).
    warnings : tuple of str
    inputs_known, outputs_known : ndarray of bool, shapes of ``inputs`` / ``outputs``, or None
        Which samples were recorded (False: missing from the log and filled in by the
        time-base alignment, a first guess the FRF stage re-estimates; see
        :mod:`hopperid.frf.gaps`); None when nothing is missing.
    missing_samples : tuple of (str, int)
        Samples missing on the common grid, per stream with gaps.
    common_span : bool
        The streams were not on one time base and were put on one grid over the span they
        all cover (a stream that ends early or starts late shortens the record).
    """

    sources: tuple[str, ...]
    sample_rate_hz: float
    time_s: np.ndarray
    inputs: np.ndarray
    input_names: tuple[str, ...]
    input_vectors: np.ndarray
    outputs: np.ndarray
    channel_names: tuple[str, ...]
    sensors: AccelerometerMap
    history: tuple[str, ...]
    warnings: tuple[str, ...]
    inputs_known: np.ndarray | None = None
    outputs_known: np.ndarray | None = None
    missing_samples: tuple[tuple[str, int], ...] = ()
    common_span: bool = False


def channel_names(setup: TestSetup) -> tuple[str, ...]:
    """Names of the accelerometer channels, ``"<sensor>.<x|y|z>"`` in sensor axes."""
    return tuple(f"{s.name}.{'xyz'[k]}" for s in setup.sensors for k in range(len(s.fields)))


def sensor_map(setup: TestSetup, model: Model, chain: Chain) -> AccelerometerMap:
    """The model map of every accelerometer channel of ``setup``.

    Parameters
    ----------
    setup : TestSetup
        Sensors with positions [m] and signed axes.
    model : Model
        The model the sensors sit on.
    chain : Chain
        The model's kinematic chain (``build_basis(model).chain``).

    Returns
    -------
    AccelerometerMap
        Rows in the order of :func:`channel_names`.
    """
    bodies = {b.name for b in model.bodies}
    for s in setup.sensors:
        if s.body not in bodies:
            raise SetupFileError(f"{setup.path}: sensor {s.name!r}: body {s.body!r} is not in "
                                 f"the model ({', '.join(sorted(bodies))})")
    check_positions(setup, *model_extent_m(model))
    return stack_maps([accelerometer_map(chain, s.body, s.position_m, s.axes, model.gravity_m_s2)
                       for s in setup.sensors])


def _field_axes(exc: SetupExcitation) -> tuple[str, ...]:
    return exc.axes or tuple(f.rsplit(".", 1)[-1] for f in exc.fields)


def _direction(force: np.ndarray, exc: SetupExcitation) -> tuple[np.ndarray, np.ndarray, str]:
    """Principal direction of a force vector's record and the force along it."""
    axes = _field_axes(exc)
    vectors = np.zeros((3, force.shape[0]))
    for k, axis in enumerate(axes):
        sign, row = signed_axis(axis)
        vectors[row, k] = sign
    hopper_axes = vectors @ force                                   # (3, n_t)
    u, s, _ = np.linalg.svd(hopper_axes, full_matrices=False)
    d = u[:, 0] * np.sign(u[np.argmax(np.abs(u[:, 0])), 0])
    spread = s[1] / s[0] if s[0] > 0 else 0.0
    note = (f"{exc.name}: force direction ({d[0]:+.3f}, {d[1]:+.3f}, {d[2]:+.3f}) in hopper axes "
            f"from the principal direction of {exc.topic} ({100 * spread:.2f} % off-axis)")
    return d, d @ hopper_axes, note


def excitation_input(exc: SetupExcitation, force: np.ndarray, model: Model,
                     chain: Chain) -> tuple[np.ndarray, np.ndarray, str]:
    """Reference signal [N], its generalized-force vector and a note, for one excitation.

    A ``dof`` excitation (the magnet on x2) is a unit force on that coordinate; a point
    force vector (a hammer) becomes one reference along its principal direction.
    """
    if exc.dof:
        vector = input_vector(exc, model, chain)
        if force.shape[0] != 1:
            raise SetupFileError(f"excitation {exc.name!r}: a dof force takes one field, "
                                 f"got {force.shape[0]}")
        return force[0], vector, ""
    direction, signal, note = _direction(force, exc)
    return signal, input_vector(exc, model, chain, direction), note


def input_vector(exc: SetupExcitation, model: Model, chain: Chain,
                 direction: np.ndarray | None = None) -> np.ndarray:
    """Generalized force of 1 N of one excitation, shape (n_dof,) (the columns of
    :attr:`Measurement.input_vectors`).

    Parameters
    ----------
    exc : SetupExcitation
    model : Model
    chain : Chain
    direction : ndarray, shape (3,), optional
        Unit direction of a point force in hopper axes (ignored for a ``dof`` force);
        default :func:`declared_direction`.

    Raises
    ------
    SetupFileError
        The dof or body is not the model's, or a point force's direction is not given and
        not declared (a force vector: its direction comes from the record).
    """
    if exc.dof:
        if exc.dof not in chain.coordinates:
            raise SetupFileError(f"excitation {exc.name!r}: dof {exc.dof!r} is not a model "
                                 f"coordinate ({', '.join(chain.coordinates)})")
        return np.eye(len(chain.coordinates))[chain.coordinates.index(exc.dof)]
    if exc.body not in {b.name for b in model.bodies}:
        raise SetupFileError(f"excitation {exc.name!r}: body {exc.body!r} is not in the model")
    direction = declared_direction(exc) if direction is None else direction
    if direction is None:
        raise SetupFileError(f"excitation {exc.name!r}: a force vector of {len(exc.fields)} "
                             "fields: its direction comes from the record")
    return generalized_force(chain, exc.body, np.asarray(exc.point_m), direction)


def declared_direction(exc: SetupExcitation) -> np.ndarray | None:
    """The unit direction in hopper axes of a point force along one declared axis (the
    record's principal direction :func:`excitation_input` finds for it, up to its sign);
    None for a force vector of several fields."""
    axes = _field_axes(exc)
    if len(axes) != 1:
        return None
    return np.eye(3)[signed_axis(axes[0])[1]]


def _check_time_base(recording: Recording, topics: list[str]) -> str:
    """Return "" when every stream shares one set of stamps, else why not."""
    streams = [get_stream(recording, t) for t in topics]
    first = streams[0]
    for s in streams:
        if s.checks.gaps:
            return (f"{s.topic} has {s.checks.gaps} missing samples in "
                    f"{len(s.checks.gap_locations)} gaps")
        if s.checks.duplicates or s.checks.backward:
            return (f"{s.topic} has {s.checks.duplicates} duplicate and {s.checks.backward} "
                    "backward stamps")
        if s.samples != first.samples or not np.array_equal(s.stamp_ns, first.stamp_ns):
            offset = (s.stamp_ns[0] - first.stamp_ns[0]) * 1e-9 if s.samples else float("nan")
            return (f"{s.topic} ({s.samples} samples, starting {offset:+.6f} s) does not share "
                    f"the stamps of {first.topic} ({first.samples} samples)")
    return ""


def present_excitations(recording: Recording, setup: TestSetup) -> tuple[SetupExcitation, ...]:
    """The setup's excitations whose topics the recording holds (a sweep has no hammer)."""
    found = tuple(e for e in setup.excitations if e.topic in recording.topics)
    if not found:
        listed = ", ".join(f"{e.name} ({e.topic})" for e in setup.excitations)
        raise StreamError(f"no excitation stream in {', '.join(recording.sources)}: none of the "
                          f"setup's excitations {listed} is there; topics: "
                          f"{', '.join(recording.topics)}")
    return found


def _aligned(recording: Recording, topics: list[str], time_base: str) -> tuple[Recording, str]:
    if time_base not in TIME_BASES:
        raise ValueError(f"{time_base=} must be one of {TIME_BASES}")
    problem = _check_time_base(recording, topics)
    if not problem:
        return recording, ""
    if time_base == "strict":
        raise StreamError(f"{', '.join(recording.sources)}: streams are not on one time base: "
                          f"{problem}; use time_base='interpolate' to put them on one grid "
                          "(band-limited: gaps Wiener-filled, offsets by FFT delay; recorded)")
    rate = get_stream(recording, topics[0]).checks.sample_rate_hz
    note = (f"streams not on one time base ({problem}): put on one {rate:.6g} Hz grid of "
            f"{topics[0]} over the span they all cover (missing samples first filled by Wiener "
            "interpolation, then re-estimated with the FRF from the samples that exist; offsets "
            "by FFT delay; other rates linearly)")
    return to_common_time_base(recording, rate, "bandlimited", topics), note


def known_on_grid(stream, grid_ns: np.ndarray, pad: int = 2) -> np.ndarray:
    """Which samples of ``grid_ns`` rest on recorded samples of ``stream`` only.

    A grid sample between two stream slots needs both (a fractional shift mixes them);
    then each gap is widened by ``pad`` samples either side (the band-limited shift
    spreads the error of a filled sample onto its neighbours).
    """
    period = 1e9 / stream.checks.sample_rate_hz
    slots = np.rint((stream.stamp_ns - stream.stamp_ns[0]) / period).astype(np.int64)
    recorded = np.zeros(slots[-1] + 1, bool)
    recorded[slots] = True
    positions = (grid_ns - stream.stamp_ns[0]) / period
    lo = np.clip(np.floor(positions + 1e-9).astype(np.int64), 0, slots[-1])
    hi = np.clip(np.ceil(positions - 1e-9).astype(np.int64), 0, slots[-1])
    known = recorded[lo] & recorded[hi]
    if pad and not np.all(lo == hi):
        known = ~np.convolve(~known, np.ones(2 * pad + 1), mode="same").astype(bool)
    return known


def _known(original: Recording, aligned: Recording, setup: TestSetup,
           excitations: tuple[SetupExcitation, ...]) -> dict:
    """Measurement fields ``inputs_known``, ``outputs_known``, ``missing_samples``."""
    grid = get_stream(aligned, setup.sensors[0].topic).stamp_ns
    masks = {t: known_on_grid(get_stream(original, t), grid)
             for t in [s.topic for s in setup.sensors] + [e.topic for e in excitations]}
    if all(m.all() for m in masks.values()):
        return {}
    outputs = np.vstack([np.tile(masks[s.topic], (len(s.fields), 1)) for s in setup.sensors])
    inputs = np.vstack([masks[e.topic] for e in excitations]) if excitations else \
        np.zeros((0, grid.size), bool)
    missing = tuple((t, int((~m).sum())) for t, m in masks.items() if not m.all())
    return dict(inputs_known=inputs, outputs_known=outputs, missing_samples=missing)


def _field_index(recording: Recording, topic: str, fields: tuple[str, ...]) -> list[int]:
    """The rows of ``fields`` in the stream of ``topic``."""
    stream = get_stream(recording, topic)
    missing = [f for f in fields if f not in stream.channels]
    if missing:
        raise StreamError(f"{topic}: no channel {missing[0]!r}; channels: "
                          f"{', '.join(stream.channels)}")
    return [stream.channels.index(f) for f in fields]


def _stack_fields(recording: Recording, topic: str, fields: tuple[str, ...]) -> np.ndarray:
    return get_stream(recording, topic).values[_field_index(recording, topic, fields)]


def _excitation_inputs(recording: Recording, excitations: Sequence[SetupExcitation], model: Model,
                       chain: Chain, samples: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The excitations' reference signals ``[input, sample]`` [N], their generalized-force
    vectors (columns) and notes (:func:`excitation_input`)."""
    signals, vectors, notes = [], [], []
    for exc in excitations:
        signal, vector, text = excitation_input(
            exc, _stack_fields(recording, exc.topic, exc.fields), model, chain)
        signals.append(signal)
        vectors.append(vector)
        notes += [text] if text else []
    inputs = np.vstack(signals) if signals else np.zeros((0, samples))
    vectors = np.column_stack(vectors) if vectors else np.zeros((len(chain.coordinates), 0))
    return inputs, vectors, notes


def _centred_outputs(recording: Recording, setup: TestSetup) -> tuple[np.ndarray, tuple[str, ...]]:
    """The sensors' channels stacked ``[channel, sample]``, each less its mean (gravity/DC)
    as :func:`~hopperid.ingest.preprocess.remove_mean` removes it, and its history lines;
    the stack is the one copy of the samples (no mean-free copy of every stream)."""
    means = channel_means(recording, [s.topic for s in setup.sensors])
    samples = get_stream(recording, setup.sensors[0].topic).samples
    outputs = np.empty((sum(len(s.fields) for s in setup.sensors), samples))
    row = 0
    for s in setup.sensors:
        rows = outputs[row:row + len(s.fields)]
        np.take(get_stream(recording, s.topic).values, _field_index(recording, s.topic, s.fields),
                axis=0, out=rows, mode="clip")   # valid rows: no buffered copy
        if s.topic in means:
            rows -= means[s.topic][0][_field_index(recording, s.topic, s.fields)][:, None]
        row += len(s.fields)
    return outputs, tuple(line for _, line in means.values())


def _declared_full_scale(recording: Recording, setup: TestSetup) -> Recording:
    """Recheck sensor and force streams against the full scale their setup entry declares."""
    declared = full_scales(setup)
    streams = []
    for stream in recording.streams:
        scale = declared.get(stream.topic)
        if scale is None:
            streams.append(stream)
            continue
        per_channel = [scale.get(c, float("nan")) for c in stream.channels]
        streams.append(recheck(stream, per_channel))
    return dataclasses.replace(recording, streams=tuple(streams))


def refuse_clipped_force(recording: Recording, excitations: Sequence[SetupExcitation]) -> None:
    """Refuse a force record with clipped samples (at its declared ``full_scale_n``, or in
    flat runs at its extremes): the input spectrum is wrong, so are the FRF and the damping
    (a clipped hammer impact biased the damping by 3 sd, then every accelerometer was
    called a gain error).

    Raises
    ------
    StreamError
        Naming the log, the excitation, its field and the first clipped sample.
    """
    for exc in excitations:
        stream = get_stream(recording, exc.topic)
        for count in stream.checks.clipped:
            if count.channel in exc.fields and count.count:
                t = stream.time_s[count.first_index] - stream.time_s[0]
                raise StreamError(
                    f"{', '.join(recording.sources)}: the force {exc.name!r} ({exc.topic} "
                    f"{count.channel}) is clipped at {count.count} samples (first at sample "
                    f"{count.first_index}, {t:.3f} s): its spectrum, the FRF and the damping "
                    "would be wrong; re-test within the range (or declare the right "
                    "full_scale_n)")


def clipped_channels(recording: Recording, setup: TestSetup) -> dict[str, str]:
    """``{channel name: description}`` of accelerometer channels with clipped samples."""
    out = {}
    for sensor in setup.sensors:
        stream = get_stream(recording, sensor.topic)
        counts = {c.channel: c for c in stream.checks.clipped}
        for k, field in enumerate(sensor.fields):
            count = counts.get(field)
            if count is not None and count.count:
                out[f"{sensor.name}.{'xyz'[k]}"] = (f"{count.count} clipped samples in "
                                                   f"{sensor.topic} {field} (first at sample "
                                                   f"{count.first_index})")
    return out


#: A channel whose peak-to-peak range is at most this fraction of the liveliest channel's
#: (120 dB below it, far under any sensor's noise) records nothing.
DEAD_FRACTION = 1e-6


def dead_channels(outputs: np.ndarray, names: Sequence[str]) -> dict[str, str]:
    """Channels that record nothing: constant (a dead, unplugged or stuck sensor axis)
    while others move. ``{name: why}``; none when every channel is alike."""
    span = np.ptp(outputs, axis=1)
    top = float(span.max()) if span.size else 0.0
    if not top > 0:
        return {}
    return {names[k]: f"constant over the record (peak-to-peak {span[k]:.3g}, the liveliest "
                      f"channel's {top:.3g}): a dead, unplugged or stuck sensor axis"
            for k in np.flatnonzero(span <= DEAD_FRACTION * top)}


def measurement_from_recording(recording: Recording, setup: TestSetup, model: Model,
                               chain: Chain, time_base: str = "interpolate",
                               drop_clipped: bool = True, output_only: bool = False
                               ) -> Measurement:
    """Aligned signals of one test and the maps that predict them.

    Parameters
    ----------
    recording : Recording
        One test (one or more files of it).
    setup : TestSetup
    model : Model
    chain : Chain
        ``build_basis(model).chain``.
    time_base : {"interpolate", "strict"}
        Streams that do not share their stamps (gaps, clock offsets, other rates or start
        times): ``"interpolate"`` puts them on the first sensor's rate over the span they
        all cover (band-limited: gaps filled by Wiener interpolation, shifts by FFT delay;
        other rates linearly), saying so in the warnings and the history, and marks which
        samples were recorded (``inputs_known``, ``outputs_known``, ``missing_samples``)
        for the FRF stage; ``"strict"`` refuses them.
    drop_clipped : bool
        Leave accelerometer channels with clipped samples out of the measurement (a
        clipped channel is not a linear response); each is named in the warnings and the
        history. The recording itself keeps them.
    output_only : bool
        Take the accelerometers alone (operational identification): no excitation stream
        is needed or read, and ``inputs`` is empty (``(0, n_t)``).

    Raises
    ------
    StreamError
        A sensor or excitation topic or field is missing, the time bases differ, or every
        channel is clipped.
    """
    excitations = () if output_only else present_excitations(recording, setup)
    full = sensor_map(setup, model, chain)
    topics = [s.topic for s in setup.sensors] + [e.topic for e in excitations]
    check_finite(recording, [(s.topic, s.fields) for s in setup.sensors]
                 + [(e.topic, e.fields) for e in excitations])
    checked = gravity_unit_warnings(recording, setup, full.rest_m_s2)
    recording, resampled = match_force_rate(recording, topics[0], [e.topic for e in excitations])
    original = _declared_full_scale(recording, setup)
    recording, note = _aligned(original, topics, time_base)
    known = _known(original, recording, setup, excitations) if note else {}
    clipped = clipped_channels(recording, setup) if drop_clipped else {}
    refuse_clipped_force(recording, excitations)
    stream = get_stream(recording, setup.sensors[0].topic)
    # the inputs first: their transients then come before the outputs' copy is held
    inputs, vectors, texts = _excitation_inputs(recording, excitations, model, chain, stream.samples)
    outputs, centred = _centred_outputs(recording, setup)
    names = channel_names(setup)
    dead = {n: why for n, why in dead_channels(outputs, names).items() if n not in clipped}   # named once
    keep = [k for k, name in enumerate(names) if name not in clipped and name not in dead]
    if not keep:
        raise StreamError(f"{', '.join(recording.sources)}: every accelerometer channel is "
                          "clipped or dead; nothing linear is left to analyse")
    dropped = [f"left out clipped channel {name}: {why}" for name, why in clipped.items()]
    dropped += [f"left out dead channel {name}: {why}" for name, why in dead.items()]
    notes = [*([note] if note else []), *texts]
    sensors = AccelerometerMap(full.displacement[keep], full.tilt[keep], full.rest_m_s2[keep])
    if known:
        known["outputs_known"] = known["outputs_known"][keep]
    return Measurement(recording.sources, stream.checks.sample_rate_hz, stream.time_s,
                       inputs, tuple(e.name for e in excitations), vectors,
                       outputs if len(keep) == len(names) else outputs[keep],
                       tuple(names[k] for k in keep), sensors,
                       (*recording.history, *centred, *resampled, *notes, *dropped),
                       (*recording.warnings, *checked, *resampled, *([note] if note else []),
                        *dropped), **known, common_span=bool(note))
