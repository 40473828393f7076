"""FRFs from records with missing samples: the gaps as unknowns, and what they cost.

A logger that drops messages leaves gaps, each stream its own. Ingest fills them by a
band-limited (Wiener) interpolation from the stream's own neighbours, which is near exact
for single drops but not for bursts: a burst of 200 samples in a sweep loses a second of
response, which no interpolation from neighbours can restore, and a spectrum built from
such a guess carries an invented transient (a made-up mode).

Here the missing samples are *unknowns* of the linear system the test measures,
``y_c = h_c * x + n_c``, wherever the other samples determine them:

- a hammer test's response lost in a burst: :func:`refill_impact_gaps` puts there the
  segment's force through the channel's H1 over the impacts it recorded completely
  (what the other impacts say of ``h_c``, not a guess from the burst's edges);
- a hammer's force samples missing in short runs: :func:`refill_impact_force` solves
  them from every response through the H1 of the complete impacts; an impact whose
  force is missing in a run that could hide a hit is left out by the impact estimator
  (``force_known``);
- runs shorter than :data:`LONG_RUN` keep the band-limited fill, near exact for a band
  well below the Nyquist frequency.

A sweep maps time to frequency: the second in which it crossed 24 Hz holds nearly all
its information at 24 Hz, which the rest of the record cannot give back (fitting a
truncated impulse response to the rest was tried: that band stays undetermined). The
estimate keeps the fill there and the variance says the lines are lost.

The information the gaps took is not given back: :func:`gap_variance_ratio` says, per
channel and line, by how much the FRF variance rises, as the ratio of the smoothed
energy of each record to that of its existing samples (response and force); a
sweep losing the second in which it crossed 24 Hz loses its information at 24 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.frf.filters import running_max, running_mean

#: Regularization of the force spectrum, relative to its peak power [-].
REGULARIZATION = 1e-4
#: Runs of missing samples this long or longer are bursts, not bridged band-limited [samples].
LONG_RUN = 5
#: Variance ratio of a line whose information is as good as gone [-].
MAX_RATIO = 1e6
#: A line with more than half its record's energy re-estimated carries no information:
#: its ratio becomes :data:`MAX_RATIO` (the re-estimate there is a guess, and an error
#: of the guess is not noise: it is a bias of the order of the signal) [-].
LOST_RATIO = 2.0


@dataclass(frozen=True)
class GapCost:
    """What the gaps cost an FRF estimate.

    Attributes
    ----------
    missing_samples : dict of str -> int
        Samples missing per stream (on the common time grid).
    variance_ratio : ndarray, shape (n_out, n_freq)
        FRF variance with the gaps over that without, per channel and line [-], >= 1.
    frequency_hz : ndarray, shape (n_freq,)
    """

    missing_samples: dict[str, int]
    variance_ratio: np.ndarray
    frequency_hz: np.ndarray

    @property
    def lost(self) -> np.ndarray:
        """``[channel, line]``: lines whose information is as good as gone (ratio
        :data:`MAX_RATIO`)."""
        return self.variance_ratio >= MAX_RATIO

    @property
    def mean_rise(self) -> float:
        """Average relative rise of the variance over the channels' lines not lost [-]."""
        kept = self.variance_ratio[~self.lost]
        return float(np.mean(kept) - 1.0) if kept.size else float("nan")

    def worst(self) -> tuple[float, float, int]:
        """``(largest relative rise [-], its frequency [Hz], its channel)`` of the lines
        not lost."""
        ratio = np.where(self.lost, 0.0, self.variance_ratio)
        c, k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        return float(ratio[c, k] - 1.0), float(self.frequency_hz[k]), int(c)

    def lost_bands_hz(self) -> list[tuple[float, float]]:
        """Frequency bands [Hz] where some channel's lines are lost."""
        any_lost = np.r_[False, self.lost.any(axis=0), False]
        edges = np.flatnonzero(np.diff(any_lost.astype(np.int8)))
        return [(float(self.frequency_hz[a]), float(self.frequency_hz[b - 1]))
                for a, b in zip(edges[::2], edges[1::2])]

    def describe(self, channels: tuple[str, ...] | None = None) -> str:
        """One sentence: samples missing, lines lost, how much the variance rose, where."""
        total = sum(self.missing_samples.values())
        streams = sum(1 for v in self.missing_samples.values() if v)
        rise, f, c = self.worst()
        name = channels[c] if channels else f"outputs[{c}]"
        text = (f"{total} samples missing across {streams} streams "
                f"({', '.join(f'{k}: {v}' for k, v in self.missing_samples.items() if v)}); ")
        if self.lost.any():
            bands = ", ".join(f"{a:.2f}-{b:.2f} Hz" for a, b in self.lost_bands_hz()[:6])
            text += (f"{100 * self.lost.mean():.2g} % of the FRF lines (channels x lines) carry no "
                     f"information any more (more than half their record re-estimated), at "
                     f"{bands}; on the others ")
        return text + (f"the FRF variance rose by {100 * self.mean_rise:.2g} % on average (at "
                       f"most {100 * rise:.3g} % near {f:.2f} Hz, {name})")


def refill_impact_gaps(inputs: np.ndarray, outputs: np.ndarray, outputs_known: np.ndarray,
                       segment_starts: np.ndarray, n_segment: int) -> np.ndarray:
    """Missing response samples of a hammer test re-estimated from the other impacts.

    For each channel and each impact segment (``n_segment`` samples from each of
    ``segment_starts``) holding a run of :data:`LONG_RUN` or more missing samples, the
    response there becomes ``irfft(H X_w)``: the segment's force ``X_w`` through the H1
    estimate ``H`` of the same channel over the segments it recorded completely (boxcar;
    the responses decay within a segment). Shorter runs keep their band-limited fill.

    Parameters
    ----------
    inputs : ndarray, shape (1, n)
        Hammer force [N].
    outputs : ndarray, shape (n_out, n)
        Responses [output unit], mean removed, missing samples first-guessed.
    outputs_known : ndarray of bool, shape (n_out, n)
    segment_starts : ndarray of int
    n_segment : int

    Returns
    -------
    ndarray, shape (n_out, n)
        A copy with only missing samples inside the impact segments changed.
    """
    y = np.array(outputs, dtype=float, copy=True)
    missing = ~_long_runs_only(np.asarray(outputs_known, bool))
    starts = [int(s) for s in segment_starts if s >= 0 and s + n_segment <= y.shape[1]]
    if not missing.any() or not starts:
        return y
    xs = np.fft.rfft(np.stack([inputs[0, s:s + n_segment] for s in starts]), axis=-1)
    for c in np.flatnonzero(missing.any(axis=1)):
        holed = np.array([missing[c, s:s + n_segment].any() for s in starts])
        if holed.all() or not holed.any():
            continue
        ys = np.fft.rfft(np.stack([y[c, s:s + n_segment] for s in starts]), axis=-1)
        power = np.sum(np.abs(xs[~holed]) ** 2, axis=0)
        h = np.sum(ys[~holed] * np.conj(xs[~holed]), axis=0) / np.maximum(
            power, REGULARIZATION * power.max())
        for k in np.flatnonzero(holed):
            s = starts[k]
            predicted = np.fft.irfft(h * xs[k], n=n_segment)
            gap = missing[c, s:s + n_segment]
            y[c, s:s + n_segment][gap] = predicted[gap]
    return y


def _segments(signal: np.ndarray, starts: list[int], n: int) -> np.ndarray:
    """``[segment, row, line]`` spectra of ``n``-sample segments of ``signal[row, sample]``."""
    return np.fft.rfft(np.stack([signal[:, s:s + n] for s in starts]), axis=-1)


def refill_impact_force(inputs: np.ndarray, outputs: np.ndarray, inputs_known: np.ndarray,
                        outputs_known: np.ndarray, segment_starts: np.ndarray,
                        n_segment: int, n_pulse: int) -> tuple[np.ndarray, np.ndarray]:
    """Force samples of a hammer test missing in short runs, solved from the responses.

    In each impact segment with force samples missing in runs shorter than
    :data:`LONG_RUN` within its first ``n_pulse`` samples (a single drop at the pulse
    changes the impact's force spectrum; later, the force is quiet and the band-limited
    fill holds), those samples are the unknowns ``d`` of the weighted least squares
    ``sum_c w_c sum_f |R_c - H_c sum_m d_m exp(-i omega m)|^2``, with ``H_c`` the H1 of
    channel ``c`` over the segments whose pulse was recorded completely and which miss
    no run of :data:`LONG_RUN` or more, ``R_c`` the segment's residual
    ``Y_c - H_c X`` and ``w_c`` its inverse residual power there: every response says
    what the force did.

    Returns
    -------
    (inputs, inputs_known) : ndarrays
        Copies, the solved samples changed and marked known.
    """
    x = np.array(inputs, dtype=float, copy=True)
    known = np.array(inputs_known, bool, copy=True)
    short = ~known[0] & _long_runs_only(known[0])
    starts = [int(s) for s in segment_starts if s >= 0 and s + n_segment <= x.shape[1]]
    holed = np.array([short[s:s + n_pulse].any() for s in starts], bool)
    long_runs = ~_long_runs_only(np.vstack([known, np.asarray(outputs_known, bool)]))
    complete = np.array([known[0, s:s + n_pulse].all() and not long_runs[:, s:s + n_segment].any()
                         for s in starts], bool)
    if not holed.any() or not complete.any():
        return x, known
    xs, ys = _segments(x, starts, n_segment)[:, 0], _segments(outputs, starts, n_segment)
    power = np.sum(np.abs(xs[complete]) ** 2, axis=0)
    h = np.sum(ys[complete] * np.conj(xs[complete])[:, None], axis=0) / np.maximum(
        power, REGULARIZATION * power.max())                                     # (ch, f)
    weight = 1.0 / np.maximum(np.mean(np.sum(np.abs(ys[complete] - h * xs[complete][:, None]) ** 2,
                                             axis=-1), axis=0), np.finfo(float).tiny)
    lines = np.full(h.shape[1], 2.0)
    lines[[0, -1]] = 1.0
    p = lines * np.sum(weight[:, None] * np.abs(h) ** 2, axis=0)
    omega = 2 * np.pi * np.arange(h.shape[1]) / n_segment
    for k in np.flatnonzero(holed):
        m = np.flatnonzero(short[starts[k]:starts[k] + n_pulse])
        e = np.exp(-1j * np.outer(omega, m))                                      # (f, M)
        q = lines * np.sum(weight[:, None] * np.conj(h) * (ys[k] - h * xs[k]), axis=0)
        a = np.real(e.conj().T @ (p[:, None] * e))
        x[0, starts[k] + m] += np.linalg.solve(a, np.real(e.conj().T @ q))
        known[0, starts[k] + m] = True
    return x, known


def _smoothed_power(signals: np.ndarray, lines: int) -> np.ndarray:
    power = np.abs(np.fft.rfft(signals, axis=-1)) ** 2
    return running_mean(power, lines)


def _lost_share(signal: np.ndarray, known: np.ndarray, lines: int) -> np.ndarray:
    """Smoothed energy of ``signal`` over that of its samples where ``known``, >= 1."""
    centred = signal - signal.mean(axis=-1, keepdims=True)
    whole = _smoothed_power(centred, lines)
    kept = _smoothed_power(np.where(known, centred, 0.0), lines)
    return np.clip(whole / np.maximum(kept, np.finfo(float).tiny), 1.0, MAX_RATIO)


def _long_runs_only(known: np.ndarray) -> np.ndarray:
    """``known`` with runs of missing samples shorter than :data:`LONG_RUN` marked known."""
    out = np.array(known, bool, copy=True)
    for row in np.atleast_2d(out):
        edges = np.flatnonzero(np.diff(np.r_[0, (~row).astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            if b - a < LONG_RUN:
                row[a:b] = True
    return out


def _ratio_on_grid(inputs: np.ndarray, outputs: np.ndarray, x_known: np.ndarray,
                   y_known: np.ndarray, lines: int, impacts: bool) -> np.ndarray:
    n = inputs.shape[1]
    ratio = np.ones((outputs.shape[0], n // 2 + 1))
    if not x_known.all():
        ratio *= n / x_known.sum()
        long_only = _long_runs_only(x_known)
        if not impacts:
            share = _lost_share(inputs[:1], x_known, lines)
            if not long_only.all():
                share = np.maximum(share, _lost_share(outputs, long_only, lines))
            ratio *= share
    for rows in _rows_by_mask(y_known):
        mask = y_known[rows[0]]
        share = np.maximum(n / mask.sum(), _lost_share(inputs[:1], mask | ~x_known, lines))
        long_only = _long_runs_only(mask)
        if not long_only.all():
            share = np.maximum(share, _lost_share(outputs[rows], long_only, lines))
        ratio[rows] *= share
    return ratio


def _rows_by_mask(known: np.ndarray) -> list[np.ndarray]:
    """Rows of ``known`` with gaps, grouped by identical masks (a stream's channels)."""
    groups: dict[bytes, list[int]] = {}
    for row in np.flatnonzero(~known.all(axis=1)):
        groups.setdefault(np.packbits(known[row]).tobytes(), []).append(int(row))
    return [np.array(g) for g in groups.values()]


def gap_variance_ratio(inputs: np.ndarray, outputs: np.ndarray, inputs_known: np.ndarray,
                       outputs_known: np.ndarray, sample_rate_hz: float,
                       frequency_hz: np.ndarray, smoothing_hz: float = 0.25,
                       impacts: bool = False) -> np.ndarray:
    """By how much the gaps raise the FRF variance, ``[channel, line]`` at ``frequency_hz``.

    The share of the information at each frequency that was measured rather than
    re-estimated, from energy spectra smoothed over ``smoothing_hz`` (at least 1 line),
    at least ``n / n_recorded`` (the record is shorter by what is missing):

    - the force's gaps: the larger of its energy over that of its recorded samples and
      each response's energy over that while the force was recorded, runs of
      :data:`LONG_RUN` samples or more (the response tells what the force did then),
      except for ``impacts`` (a hammer test, whose estimator leaves out the impacts
      with missing force, so that its variance counts them already: then only the
      record's length);
    - a channel's gaps: the larger of the force's energy over that of the force while
      the channel recorded (a sweep that loses the second in which it crossed 24 Hz
      loses its information at 24 Hz) and the response's energy over that of its
      samples outside runs of :data:`LONG_RUN` or more (an impact's lost decay; shorter
      runs are bridged band-limited, their loss is the record's length).

    The two multiply (the variance scales as ``1 / |X|^2`` and with the response's noise
    share); when some run is long, the ratio is spread over that run's resolution
    (``2 / T`` Hz for a run of ``T`` s: a re-estimated stretch errs over its sidelobes);
    a line whose ratio reaches :data:`LOST_RATIO` gets :data:`MAX_RATIO`. Random single
    drops of a fraction ``p`` give about ``1 / (1 - p)^2``.
    """
    n = inputs.shape[1]
    lines = max(int(round(smoothing_hz * n / sample_rate_hz)), 1)
    grid = np.fft.rfftfreq(n, d=1.0 / sample_rate_hz)
    x_known = np.asarray(inputs_known[0], bool)
    y_known = np.asarray(outputs_known, bool)
    ratio = _ratio_on_grid(inputs, outputs, x_known, y_known, lines, impacts)
    longest = _longest_run(x_known, y_known)
    if longest >= LONG_RUN:
        spread = max(int(round(2.0 * n / longest)), 1)
        ratio = running_max(ratio, spread)
    ratio[ratio >= LOST_RATIO] = MAX_RATIO
    return np.stack([np.interp(frequency_hz, grid, r) for r in ratio])


def _longest_run(*known: np.ndarray) -> int:
    """Longest run of missing samples in any row of the masks [samples], >= 1."""
    longest = 1
    for mask in known:
        for row in np.atleast_2d(~mask):
            edges = np.flatnonzero(np.diff(np.r_[0, row.astype(np.int8), 0]))
            if edges.size:
                longest = max(longest, int(np.max(edges[1::2] - edges[::2])))
    return longest
