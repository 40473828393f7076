"""Stream checks: sample rate, gaps, duplicate and backward stamps, non-finite and clipped
samples, computed from exact integer stamps [ns] and channels x samples values.

Nothing here changes the data; every function returns a new frozen result.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import StreamError

#: Minimum length of a flat run at a channel's extreme value counted as clipping when no
#: full scale is declared.
MIN_CLIP_RUN = 3

#: An interval longer than this many nominal periods is a gap.
GAP_FACTOR = 1.5


@dataclass(frozen=True)
class Gap:
    """Missing samples inferred from the stamps.

    Attributes
    ----------
    index : int
        Index of the first sample after the gap.
    time_s : float
        Time of the last sample before the gap [s].
    missing : int
        Number of samples missing in the gap.
    """

    index: int
    time_s: float
    missing: int


@dataclass(frozen=True)
class ChannelCount:
    """How many samples of one channel are affected, and the first one (-1 if none)."""

    channel: str
    count: int
    first_index: int


@dataclass(frozen=True)
class StreamChecks:
    """What the stamps and values of a stream tell about its quality.

    Attributes
    ----------
    sample_rate_hz : float
        Sample rate [Hz] fitted to the intervals between increasing stamps, gaps counted
        as whole numbers of periods (nan with fewer than two distinct stamps).
    gaps : int
        Number of missing samples inferred from the stamps.
    gap_locations : tuple of Gap
        Where the samples are missing.
    duplicates, backward : int
        Number of stamps equal to / earlier than the previous stamp.
    duplicate_indices, backward_indices : tuple of int
        Indices of those samples.
    nonfinite, clipped : tuple of ChannelCount
        NaN/inf and clipped samples, one entry per channel.
    full_scale : tuple of float
        Declared full scale per channel (nan where none was declared; clipping is then
        a flat run of at least ``MIN_CLIP_RUN`` samples at the channel's extreme value).
    warnings : tuple of str
        One sentence per problem found.
    """

    sample_rate_hz: float
    gaps: int
    gap_locations: tuple[Gap, ...]
    duplicates: int
    duplicate_indices: tuple[int, ...]
    backward: int
    backward_indices: tuple[int, ...]
    nonfinite: tuple[ChannelCount, ...]
    clipped: tuple[ChannelCount, ...]
    full_scale: tuple[float, ...]
    warnings: tuple[str, ...]

    @property
    def total_clipped(self) -> int:
        """Clipped samples summed over channels."""
        return sum(c.count for c in self.clipped)

    @property
    def total_nonfinite(self) -> int:
        """Non-finite samples summed over channels."""
        return sum(c.count for c in self.nonfinite)


def estimate_rate(stamp_ns: np.ndarray) -> tuple[float, np.ndarray]:
    """Fit the sample rate to the stamps, counting gaps as whole periods.

    Parameters
    ----------
    stamp_ns : ndarray of int64, shape (samples,)
        Stamps [ns], in file order.

    Returns
    -------
    rate_hz : float
        Samples per second [Hz]: the number of periods spanned by the increasing intervals
        over their total length; nan if there is no increasing interval.
    periods : ndarray of int64, shape (samples - 1,)
        Each interval in whole periods (0 for duplicate or backward stamps).
    """
    d = np.diff(np.asarray(stamp_ns, dtype=np.int64))
    up = d[d > 0]
    if up.size == 0:
        return float("nan"), np.zeros(d.shape, dtype=np.int64)
    period = float(np.median(up))
    for _ in range(2):  # refine: the median of a jittery stream is a fair first guess
        k = np.maximum(np.rint(up / period), 1.0)
        period = float(up.sum() / k.sum())
    periods = np.where(d > 0, np.maximum(np.rint(d / period), 1.0), 0).astype(np.int64)
    return 1e9 / period, periods


def _gaps(stamp_ns: np.ndarray, periods: np.ndarray) -> tuple[Gap, ...]:
    where = np.flatnonzero(periods > 1)
    t0 = stamp_ns[0] if stamp_ns.size else 0
    return tuple(
        Gap(index=int(i + 1), time_s=float(stamp_ns[i] - t0) * 1e-9, missing=int(periods[i] - 1))
        for i in where
    )


def _first(mask: np.ndarray) -> int:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else -1


def _flat_extreme_runs(x: np.ndarray, min_run: int) -> np.ndarray:
    """Mask of samples in runs of >= ``min_run`` equal values at the max or min of ``x``.

    A constant channel (an unused field, e.g. a force sensor's zero torque) has no range to
    be clipped at: nothing in it is flagged.
    """
    mask = np.zeros(x.shape, dtype=bool)
    finite = x if np.isfinite(x).all() else x[np.isfinite(x)]
    if finite.size == 0 or np.max(finite) == np.min(finite):
        return mask
    for extreme in (np.max(finite), np.min(finite)):
        at = x == extreme
        if np.count_nonzero(at) < min_run:  # the usual case: no run can be long enough
            continue
        edges = np.diff(np.concatenate(([0], at.view(np.int8), [0])))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        for a, b in zip(starts, stops):
            if b - a >= min_run:
                mask[a:b] = True
    return mask


def clipped_mask(values: np.ndarray, full_scale: Sequence[float]) -> np.ndarray:
    """Mask of clipped samples, channels x samples.

    Parameters
    ----------
    values : ndarray, shape (channels, samples)
    full_scale : sequence of float, one per channel
        Declared full scale (same unit as the channel); a sample is clipped when
        ``|value| >= full_scale`` (a positive full scale; a channel resting at zero is
        never clipped). Where nan, flat runs of at least ``MIN_CLIP_RUN`` samples at the
        extreme values of a channel that varies count as clipped; a constant channel is
        not clipped.
    """
    mask = np.zeros(values.shape, dtype=bool)
    for c, fs in enumerate(full_scale):
        if np.isfinite(fs) and fs > 0:
            mask[c] = np.abs(values[c]) >= fs
        else:
            mask[c] = _flat_extreme_runs(values[c], MIN_CLIP_RUN)
    return mask


def check_stream(
    topic: str,
    stamp_ns: np.ndarray,
    values: np.ndarray,
    channels: Sequence[str],
    full_scale: Sequence[float] | None = None,
) -> StreamChecks:
    """Check the stamps and values of one stream.

    Parameters
    ----------
    topic : str
        Named in the warnings.
    stamp_ns : ndarray of int64, shape (samples,)
        Stamps [ns] in file order.
    values : ndarray of float64, shape (channels, samples)
    channels : sequence of str
        Channel names (for the per-channel counts).
    full_scale : sequence of float, optional
        Declared full scale per channel (nan: none); default none for all.

    Returns
    -------
    StreamChecks
    """
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    fs = tuple(float(f) for f in full_scale) if full_scale is not None else (float("nan"),) * len(channels)
    if len(fs) != len(channels):
        raise StreamError(f"{topic}: {len(fs)} full-scale values for {len(channels)} channels")
    rate, periods = estimate_rate(stamp_ns)
    d = np.diff(stamp_ns)
    dup, back = np.flatnonzero(d == 0) + 1, np.flatnonzero(d < 0) + 1
    bad = ~np.isfinite(values)
    clip = clipped_mask(values, fs)
    gaps = _gaps(stamp_ns, periods)
    checks = StreamChecks(
        sample_rate_hz=rate,
        gaps=int(sum(g.missing for g in gaps)),
        gap_locations=gaps,
        duplicates=int(dup.size),
        duplicate_indices=tuple(int(i) for i in dup),
        backward=int(back.size),
        backward_indices=tuple(int(i) for i in back),
        nonfinite=tuple(ChannelCount(ch, int(bad[c].sum()), _first(bad[c])) for c, ch in enumerate(channels)),
        clipped=tuple(ChannelCount(ch, int(clip[c].sum()), _first(clip[c])) for c, ch in enumerate(channels)),
        full_scale=fs,
        warnings=(),
    )
    return _with_warnings(topic, checks)


def _with_warnings(topic: str, c: StreamChecks) -> StreamChecks:
    w = []
    if c.gaps:
        first = c.gap_locations[0]
        w.append(
            f"{topic}: {c.gaps} missing samples in {len(c.gap_locations)} gaps "
            f"(first before sample {first.index}, at {first.time_s:.6f} s)"
        )
    if c.duplicates:
        w.append(f"{topic}: {c.duplicates} duplicate stamps (first at sample {c.duplicate_indices[0]})")
    if c.backward:
        w.append(f"{topic}: {c.backward} stamps go backward (first at sample {c.backward_indices[0]})")
    for kind, counts in (("non-finite (NaN/inf)", c.nonfinite), ("clipped", c.clipped)):
        for cc in counts:
            if cc.count:
                w.append(f"{topic}: channel {cc.channel}: {cc.count} {kind} samples (first at sample {cc.first_index})")
    return StreamChecks(**{**c.__dict__, "warnings": tuple(w)})
