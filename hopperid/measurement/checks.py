"""Checks of a test's data against what the setup declares, before any analysis.

- :func:`check_finite`: a NaN or infinite sample is refused, naming the file, topic,
  field, sample and time (not ``outputs[0] contains NaN at sample 5000``).
- :func:`gravity_unit_warnings`: at rest an accelerometer reads gravity (+-9.81 m/s^2
  along the vertical); the mean of each sensor's record, against the reading the model
  predicts at rest, tells whether the declared unit is right (``g`` logged as m/s^2 reads
  1/9.81 of it; mm/s^2 logged as m/s^2 reads 1000 times it).
- :func:`match_force_rate`: a force stream at another sample rate than the accelerometers
  is resampled onto their rate band-limited (polyphase, :func:`scipy.signal.resample_poly`)
  when the rates are in a small rational ratio, and refused otherwise; never interpolated
  linearly (which low-passes the force and biases the damping).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from hopperid.errors import StreamError
from hopperid.ingest import Recording, TestSetup, get_stream
from hopperid.ingest.recording import make_stream

#: Mean reading / predicted rest reading outside this range contradicts the declared unit.
GRAVITY_RATIO_RANGE = (0.7, 1.4)
#: Rate ratios up to this denominator are resampled; others refused.
MAX_RATE_DENOMINATOR = 50
_UNIT_GUESSES = ((1 / 9.80665, "g, not m/s^2"), (9.80665, "m/s^2, not g"),
                 (1000.0, "mm/s^2, not m/s^2"), (1e-3, "m/s^2 while mm/s^2 is declared"))


def check_finite(recording: Recording, topics_fields: Sequence[tuple[str, Sequence[str]]]) -> None:
    """Refuse NaN or infinite samples in the channels a test uses.

    Raises
    ------
    StreamError
        ``FILE: TOPIC FIELD: NaN at sample K (t = T s); N non-finite samples``.
    """
    for topic, fields in topics_fields:
        stream = get_stream(recording, topic)
        for field in fields:
            if field not in stream.channels:
                continue                       # named by the caller's own check
            values = stream.values[stream.channels.index(field)]
            bad = ~np.isfinite(values)
            if bad.any():
                k = int(np.argmax(bad))
                kind = "NaN" if np.isnan(values[k]) else "an infinite value"
                t = stream.time_s[k] - stream.time_s[0] if stream.samples else 0.0
                raise StreamError(f"{stream.source}: {topic} {field}: {kind} at sample {k} "
                                  f"(t = {t:.6g} s); {int(bad.sum())} non-finite sample(s) "
                                  "in all: repair or cut the record")


def _guess(ratio: float) -> str:
    best = min(_UNIT_GUESSES, key=lambda g: abs(np.log(ratio / g[0])))
    return f" (the values look like {best[1]})" if abs(np.log(ratio / best[0])) < 0.2 else ""


def gravity_unit_warnings(recording: Recording, setup: TestSetup,
                          rest_m_s2: np.ndarray) -> list[str]:
    """Sensors whose mean reading contradicts gravity in the declared unit.

    Parameters
    ----------
    recording : Recording
        Raw streams (before the mean is removed), values in SI as declared.
    setup : TestSetup
    rest_m_s2 : ndarray, shape (n_channels,)
        The model's reading of every setup channel at rest (sensor order, 3 per sensor).

    Returns
    -------
    list of str
        One warning per contradicting sensor ("" when none).
    """
    out, k = [], 0
    g = float(np.linalg.norm(rest_m_s2[:3])) if rest_m_s2.size >= 3 else 9.81
    for sensor in setup.sensors:
        n = len(sensor.fields)
        expected = rest_m_s2[k: k + n]
        k += n
        stream = get_stream(recording, sensor.topic)
        if not stream.samples or any(f not in stream.channels for f in sensor.fields):
            continue
        rows = [stream.channels.index(f) for f in sensor.fields]
        mean = np.nanmean(stream.values[rows], axis=1)
        if np.linalg.norm(expected) < 0.5 * g or not np.all(np.isfinite(mean)):
            continue          # a sensor with no axis near the vertical: no reference
        ratio = float(np.linalg.norm(mean) / np.linalg.norm(expected))
        lo, hi = GRAVITY_RATIO_RANGE
        if not lo <= ratio <= hi:
            unit = stream.units[rows[0]] if stream.units else "m/s^2"
            out.append(f"{stream.source}: {sensor.topic} ({sensor.name}): at rest it should "
                       f"read gravity, {np.linalg.norm(expected):.3g} {unit}, but its mean "
                       f"reading is {np.linalg.norm(mean):.3g} {unit} ({ratio:.3g} times): "
                       f"the data contradict the declared unit{_guess(ratio)}")
    return out


def _resampled(stream, reference, ratio: Fraction):
    """``stream`` resampled by ``ratio``; on ``reference``'s stamps when it then matches them
    to within half a sample."""
    from scipy.signal import resample_poly

    rate_hz = reference.checks.sample_rate_hz
    values = resample_poly(stream.values, ratio.numerator, ratio.denominator, axis=1)
    stamps = stream.stamp_ns[0] + np.rint(np.arange(values.shape[1]) * 1e9 / rate_hz)
    if stamps.size == reference.samples and \
            np.max(np.abs(stamps - reference.stamp_ns)) < 0.5e9 / rate_hz:
        stamps = reference.stamp_ns
    return make_stream(stream.topic, stream.message_type, stream.encoding,
                       stamps.astype(np.int64), stream.channels, stream.units, values,
                       stream.source)


def match_force_rate(recording: Recording, sensor_topic: str,
                     force_topics: Sequence[str]) -> tuple[Recording, list[str]]:
    """Put force streams at another rate onto the accelerometers' rate, band-limited.

    Returns
    -------
    recording : Recording
    notes : list of str
        What was resampled (for the history and the warnings).

    Raises
    ------
    StreamError
        The rates are not in a ratio ``p/q`` with ``q <= MAX_RATE_DENOMINATOR``, or a
        stream has gaps (resample it after the gaps are dealt with).
    """
    reference = get_stream(recording, sensor_topic)
    rate = reference.checks.sample_rate_hz
    streams, notes = list(recording.streams), []
    for i, stream in enumerate(streams):
        if stream.topic not in force_topics or not stream.samples:
            continue
        own = stream.checks.sample_rate_hz
        if not (own > 0 and rate > 0) or abs(own / rate - 1) < 1e-3:
            continue
        ratio = Fraction(rate / own).limit_denominator(MAX_RATE_DENOMINATOR)
        if abs(float(ratio) * own / rate - 1) > 1e-4 or stream.checks.gaps:
            raise StreamError(f"{stream.source}: {stream.topic} is sampled at {own:.6g} Hz, "
                              f"the accelerometers ({sensor_topic}) at {rate:.6g} Hz"
                              + (" and it has gaps" if stream.checks.gaps else "")
                              + ": log the force at the accelerometers' rate, or resample "
                              "it (band-limited) before")
        streams[i] = _resampled(stream, reference, ratio)
        notes.append(f"{stream.source}: {stream.topic} resampled from {own:.6g} Hz to the "
                     f"accelerometers' {rate:.6g} Hz (polyphase, band-limited, x{ratio})")
    return dataclasses.replace(recording, streams=tuple(streams)), notes
