"""Explicit preprocessing: every function returns a new recording whose history says
what was done. Nothing here is ever applied implicitly by a reader."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from hopperid.errors import StreamError
from hopperid.ingest.bandlimited import fill_gaps, fractional_delay, sinc_interpolate
from hopperid.ingest.recording import Recording, Stream, get_stream, make_stream

METHODS = ("linear", "nearest", "previous", "bandlimited")


def _selected(recording: Recording, topics: Sequence[str] | None) -> list[str]:
    wanted = list(recording.topics) if topics is None else list(topics)
    for t in wanted:
        get_stream(recording, t)  # raises naming the topics there are
    return wanted


def remove_mean(recording: Recording, topics: Sequence[str] | None = None) -> Recording:
    """Subtract each channel's mean (gravity / DC) from the streams of ``topics``.

    Parameters
    ----------
    recording : Recording
    topics : sequence of str, optional
        Default: every stream.

    Returns
    -------
    Recording
        New streams (checks recomputed); the history lists the means removed, with units.
        Non-finite samples are ignored in the mean and stay as they are.
    """
    means = channel_means(recording, topics)
    streams = tuple(_restream(s, s.stamp_ns, s.values - means[s.topic][0][:, None])
                    if s.topic in means else s for s in recording.streams)
    history = (*recording.history, *(line for _, line in means.values()))
    return replace(recording, streams=streams, history=history)


def channel_means(recording: Recording, topics: Sequence[str] | None = None
                  ) -> dict[str, tuple[np.ndarray, str]]:
    """Each channel's mean [channel unit] of the streams of ``topics``, as
    :func:`remove_mean` subtracts it, with the history line that says so.

    Non-finite samples are ignored (a channel with none finite has mean 0); streams
    without samples are left out. For subtracting the means from arrays already taken
    from the streams, without a second copy of every stream.

    Parameters
    ----------
    recording : Recording
    topics : sequence of str, optional
        Default: every stream.

    Returns
    -------
    dict
        ``{topic: (mean[channel], history line)}``, in recording order.
    """
    wanted = set(_selected(recording, topics))
    out = {}
    for s in recording.streams:
        if s.topic not in wanted or s.samples == 0:
            continue
        if np.isfinite(s.values).all():  # the usual case: a plain mean
            mean = s.values.mean(axis=1)
        else:
            finite = np.where(np.isfinite(s.values), s.values, np.nan)
            mean = np.nanmean(finite, axis=1) if np.isfinite(finite).any() else np.zeros(len(s.channels))
            mean = np.nan_to_num(mean)
        desc = ", ".join(f"{c} {m:.6g} {u}" for c, m, u in zip(s.channels, mean, s.units))
        out[s.topic] = (mean, f"removed mean from {s.topic} (gravity/DC): {desc}")
    return out


def _restream(s: Stream, stamp_ns: np.ndarray, values: np.ndarray) -> Stream:
    return make_stream(s.topic, s.message_type, s.encoding, stamp_ns, s.channels, s.units, values, s.source, s.checks.full_scale)


def _bandlimited(s: Stream, grid_ns: np.ndarray) -> np.ndarray:
    """Fill the stream's gaps (Wiener), then shift it onto ``grid_ns`` (FFT delay).

    A grid within 1 % of the stream's rate is reached by an FFT delay (same rate) or a
    windowed-sinc interpolation (clock drift); other rates fall back to linear.
    """
    period = 1e9 / s.checks.sample_rate_hz
    grid_period = float(np.median(np.diff(grid_ns))) if grid_ns.size > 1 else period
    if abs(grid_period / period - 1) > 0.01:
        return _resample(s, grid_ns, "linear")
    slots = np.rint((s.stamp_ns - s.stamp_ns[0]) / period).astype(np.int64)
    known = np.zeros(slots[-1] + 1, bool)
    known[slots] = True
    own = np.zeros((len(s.channels), known.size))
    own[:, slots] = s.values
    own = fill_gaps(own, known)
    positions = (grid_ns - s.stamp_ns[0]) / period           # in own samples
    if abs(grid_period / period - 1) > 1e-9:                   # another rate: clock drift
        return sinc_interpolate(own, positions)
    whole = int(np.floor(positions[0]))
    shifted = fractional_delay(own, positions[0] - whole) if positions[0] != whole else own
    return shifted[:, whole:whole + grid_ns.size]


def _resample(s: Stream, grid_ns: np.ndarray, method: str) -> np.ndarray:
    t = (s.stamp_ns - grid_ns[0]).astype(np.float64)
    g = (grid_ns - grid_ns[0]).astype(np.float64)
    if method == "bandlimited":
        return _bandlimited(s, grid_ns)
    if method == "linear":
        return np.stack([np.interp(g, t, v) for v in s.values]) if len(s.channels) else np.zeros((0, g.size))
    idx = np.searchsorted(t, g, side="right") - 1  # previous sample
    if method == "nearest":
        nxt = np.minimum(idx + 1, t.size - 1)
        idx = np.where(np.abs(t[nxt] - g) < np.abs(g - t[np.maximum(idx, 0)]), nxt, idx)
    return s.values[:, np.clip(idx, 0, t.size - 1)]


def to_common_time_base(recording: Recording, rate_hz: float, method: str = "linear", topics: Sequence[str] | None = None) -> Recording:
    """Put streams on one time grid, explicitly, over the span they all cover.

    Parameters
    ----------
    recording : Recording
    rate_hz : float
        Rate of the common grid [Hz]; the grid starts at the latest first stamp and ends
        at or before the earliest last stamp.
    method : {"linear", "nearest", "previous", "bandlimited"}
        Interpolation between samples. ``"bandlimited"`` (for a grid at the stream's own
        rate) fills missing samples by Wiener interpolation from the stream's spectrum
        and shifts by an exact FFT delay (:mod:`hopperid.ingest.bandlimited`); linear
        interpolation distorts content near the Nyquist frequency.
    topics : sequence of str, optional
        Streams to resample (default all); others are kept as they are.

    Returns
    -------
    Recording
        The history says, per stream, the grid, the method, how many samples before and
        after the common span were left out, and how many gaps were interpolated over.

    Raises
    ------
    StreamError
        Bad rate or method, stamps not strictly increasing, or no common span.
    """
    if not rate_hz > 0 or method not in METHODS:
        raise StreamError(f"{rate_hz=} must be > 0 and {method=} one of {METHODS}")
    wanted = _selected(recording, topics)
    chosen = [get_stream(recording, t) for t in wanted]
    for s in chosen:
        if s.samples < 2 or (np.diff(s.stamp_ns) <= 0).any():
            raise StreamError(f"{s.topic}: needs >= 2 strictly increasing stamps to be resampled")
    start, stop = max(s.stamp_ns[0] for s in chosen), min(s.stamp_ns[-1] for s in chosen)
    if stop < start:
        raise StreamError(f"streams {', '.join(wanted)} do not overlap in time")
    n = int(np.floor((stop - start) * 1e-9 * rate_hz + 1e-9)) + 1
    grid = start + np.rint(np.arange(n) * (1e9 / rate_hz)).astype(np.int64)
    history, new = list(recording.history), {}
    for s in chosen:
        new[s.topic] = _restream(s, grid, _resample(s, grid, method))
        before, after = int((s.stamp_ns < start).sum()), int((s.stamp_ns > grid[-1]).sum())
        history.append(
            f"resampled {s.topic} ({s.samples} samples, {s.checks.sample_rate_hz:.6g} Hz) to {n} samples at "
            f"{rate_hz:g} Hz from {start} ns ({method}); left out {before} samples before and {after} after "
            f"the common span; interpolated over {s.checks.gaps} missing samples in {len(s.checks.gap_locations)} gaps"
        )
    streams = tuple(new.get(s.topic, s) for s in recording.streams)
    return replace(recording, streams=streams, history=tuple(history))
