"""FRF of instrumented-hammer tests: impact detection, force and exponential windows, H1.

Each impact gives one segment that starts ``pre_trigger_s`` before the force first
crosses the trigger level and lasts ``window_s``. The force keeps a force window (ones
from the segment start to ``force_window_s`` after the trigger, a half-cosine taper, zeros
after) that removes the noise recorded once the hammer has left. Both force and responses
are multiplied by the same ``exp(-(t - t_trigger) / tau)``: then the windowed pair is the
response of the system with every pole moved by ``-1/tau``, exactly, and
:func:`correct_exponential_window_poles` moves poles identified from ``H`` back. The
segments are averaged into H1 (one input: the hammer).

A second hit within a segment (a *double hit*) is detected as a second crossing of the
trigger level after the force has fallen below half of it; by default such impacts are
dropped and a warning gives their count and sample indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hopperid.errors import IdentificationError, SignalError
from hopperid.frf._checks import as_input_output, warn
from hopperid.frf.estimators import frf_from_spectra
from hopperid.frf.result import FrfEstimate
from hopperid.frf.spectra import SegmentSpectra, average_spectral_matrices, density_scale

DOUBLE_HIT_POLICIES = ("drop", "keep", "error")


@dataclass(frozen=True)
class ImpactDetection:
    """Impacts found in a force record.

    Attributes
    ----------
    trigger_samples : ndarray of int
        Sample where each impact first crosses the trigger level.
    segment_starts : ndarray of int
        First sample of each impact's segment (trigger minus pre-trigger).
    double_hit : ndarray of bool
        Whether a second hit falls inside the impact's segment.
    n_truncated : int
        Impacts left out because their segment runs past either end of the record.
    trigger_level : float
        Absolute force level used [N].
    """

    trigger_samples: np.ndarray
    segment_starts: np.ndarray
    double_hit: np.ndarray
    n_truncated: int
    trigger_level: float


def _hit_onsets(force: np.ndarray, level: float) -> np.ndarray:
    """Samples where ``|force|`` rises through ``level`` after having fallen below half
    of it (hysteresis, so noise on a pulse does not count as new hits)."""
    magnitude = np.abs(force)
    onsets, armed = [], True
    for k in np.flatnonzero((magnitude > level) | (magnitude < level / 2)):
        if magnitude[k] > level and armed:
            onsets.append(k)
            armed = False
        elif magnitude[k] < level / 2:
            armed = True
    return np.asarray(onsets, dtype=int)


def detect_impacts(
    force: np.ndarray,
    sample_rate_hz: float,
    *,
    window_s: float,
    pre_trigger_s: float = 0.01,
    trigger_fraction: float = 0.1,
) -> ImpactDetection:
    """Find the impacts of a hammer force record.

    Parameters
    ----------
    force : array_like, shape (n_samples,)
        Hammer force [N].
    sample_rate_hz : float
        Sampling rate [Hz].
    window_s : float
        Segment length per impact [s]; a later hit inside it is a double hit.
    pre_trigger_s : float
        Samples kept before the trigger [s].
    trigger_fraction : float
        Trigger level as a fraction of the largest ``|force|`` [-].

    Returns
    -------
    ImpactDetection
    """
    force = np.ravel(force)
    level = trigger_fraction * float(np.max(np.abs(force)))
    if level <= 0:
        raise IdentificationError("the force record is zero everywhere: no impact to detect")
    n_window = int(round(window_s * sample_rate_hz))
    n_pre = int(round(pre_trigger_s * sample_rate_hz))
    if not 0 <= n_pre < n_window:
        raise SignalError(f"{pre_trigger_s=} must be >= 0 and shorter than {window_s=}")
    onsets = _hit_onsets(force, level)
    triggers, doubles = [], []
    for onset in onsets:
        if triggers and onset < triggers[-1] - n_pre + n_window:
            doubles[-1] = True
            continue
        triggers.append(int(onset))
        doubles.append(False)
    triggers_arr, doubles_arr = np.asarray(triggers, dtype=int), np.asarray(doubles, dtype=bool)
    starts = triggers_arr - n_pre
    fits = (starts >= 0) & (starts + n_window <= force.size)
    return ImpactDetection(
        triggers_arr[fits], starts[fits], doubles_arr[fits], int((~fits).sum()), level
    )


def force_window(n_samples: int, n_flat: int, n_taper: int) -> np.ndarray:
    """Ones for ``n_flat`` samples, a half-cosine down to 0 over ``n_taper``, then zeros."""
    window = np.zeros(n_samples)
    window[: min(n_flat, n_samples)] = 1.0
    taper = 0.5 * (1.0 + np.cos(np.pi * np.arange(1, n_taper + 1) / (n_taper + 1)))
    stop = min(n_flat + n_taper, n_samples)
    window[n_flat:stop] = taper[: stop - n_flat]
    return window


def exponential_window(
    n_samples: int, sample_rate_hz: float, tau_s: float, n_pre: int
) -> np.ndarray:
    """``exp(-(t - t_trigger) / tau)`` over a segment whose trigger is sample ``n_pre``."""
    t = (np.arange(n_samples) - n_pre) / sample_rate_hz
    return np.exp(-t / tau_s)


def correct_exponential_window_poles(poles: np.ndarray, tau_s: float) -> np.ndarray:
    """Undo the exponential window's shift of the poles.

    The window ``exp(-t / tau)`` turns every ``exp(lambda t)`` into
    ``exp((lambda - 1/tau) t)``: it adds ``1/tau`` to ``-Re(lambda)``. The true poles are
    ``lambda_identified + 1/tau``.

    Parameters
    ----------
    poles : array_like, complex
        Poles identified from the windowed FRF [rad/s].
    tau_s : float
        The window's time constant, ``FrfEstimate.exponential_window_tau_s`` [s].

    Returns
    -------
    ndarray, complex
        Corrected poles [rad/s], same shape.
    """
    if not (math.isfinite(tau_s) and tau_s > 0):
        raise IdentificationError(f"{tau_s=} must be a positive, finite time constant [s]")
    return np.asarray(poles, dtype=complex) + 1.0 / tau_s


def _select_impacts(
    detection: ImpactDetection, double_hits: str
) -> tuple[np.ndarray, dict[str, Any]]:
    """Apply the double-hit policy; return the kept segment starts and the counts."""
    if double_hits not in DOUBLE_HIT_POLICIES:
        raise IdentificationError(f"{double_hits=} must be one of {DOUBLE_HIT_POLICIES}")
    doubles = detection.trigger_samples[detection.double_hit]
    if doubles.size:
        where = ", ".join(str(int(s)) for s in doubles[:10])
        message = f"{doubles.size} double hit(s) at trigger samples {where}"
        if double_hits == "error":
            raise IdentificationError(message)
        action = "dropped" if double_hits == "drop" else "kept"
        warn(f"{message}; {action} (double_hits={double_hits!r})")
    keep = (
        ~detection.double_hit
        if double_hits == "drop"
        else np.ones(detection.double_hit.shape, bool)
    )
    counts = dict(
        n_impacts_detected=int(detection.trigger_samples.size + detection.n_truncated),
        n_impacts_truncated=detection.n_truncated,
        n_double_hits=int(doubles.size),
        double_hit_trigger_samples=tuple(int(s) for s in doubles),
        n_impacts_used=int(keep.sum()),
    )
    return detection.segment_starts[keep], counts


#: Missing force samples up to this long after a trigger make the impact unusable [s].
PULSE_GUARD_S = 0.05
#: A run of this many missing force samples in a segment could hide a hit [samples].
HIDDEN_HIT_SAMPLES = 5


def _known_force_impacts(starts: np.ndarray, counts: dict[str, Any], known: np.ndarray,
                         n: int, n_guard: int) -> tuple[np.ndarray, dict[str, Any]]:
    """Leave out impacts whose force is not known (see ``force_known``); count them."""
    missing = ~known
    runs = np.flatnonzero(np.diff(np.r_[0, missing.astype(np.int8), 0]))
    long_runs = [(a, b) for a, b in zip(runs[::2], runs[1::2]) if b - a >= HIDDEN_HIT_SAMPLES]
    keep = np.array([not missing[s:s + n_guard].any()
                     and not any(a < s + n and b > s for a, b in long_runs) for s in starts], bool)
    if not keep.all():
        where = ", ".join(str(int(s)) for s in starts[~keep][:10])
        warn(f"{int((~keep).sum())} impact(s) left out: force samples missing at the pulse or "
             f"in a run of >= {HIDDEN_HIT_SAMPLES} (segments starting at samples {where})")
    counts = counts | dict(n_impacts_force_missing=int((~keep).sum()),
                           n_impacts_used=int(keep.sum()))
    return starts[keep], counts


def _impact_segments(
    x: np.ndarray,
    y: np.ndarray,
    starts: np.ndarray,
    windows: tuple[np.ndarray, np.ndarray],
    sample_rate_hz: float,
) -> tuple[SegmentSpectra, SegmentSpectra]:
    """Windowed FFTs of the impact segments, one density scale for both sides."""
    input_window, output_window = windows
    n = input_window.size
    flat = np.ones(n)
    scale = density_scale(flat, sample_rate_hz)
    frequency_hz = np.fft.rfftfreq(n, d=1.0 / sample_rate_hz)
    return (
        SegmentSpectra(frequency_hz, _windowed_fft(x, starts, input_window), scale, flat, 0),
        SegmentSpectra(frequency_hz, _windowed_fft(y, starts, output_window), scale, flat, 0),
    )


def _windowed_fft(signals: np.ndarray, starts: np.ndarray, window: np.ndarray) -> np.ndarray:
    """FFTs ``[segment, channel, line]`` of the segments from ``starts``, one segment at a
    time into the result (the segments of a long hammer test are about the whole record:
    no windowed copy of them all beside their FFTs)."""
    n = window.size
    ffts = np.empty((len(starts), signals.shape[0], n // 2 + 1), dtype=np.complex128)
    for k, s in enumerate(starts):
        ffts[k] = np.fft.rfft(signals[:, s : s + n] * window, axis=-1)
    return ffts


def _pulse_end_s(
    force: np.ndarray, triggers: np.ndarray, level: float, sample_rate_hz: float
) -> float:
    """Longest time [s] from a trigger until the force first falls below the trigger level."""
    longest = 0
    for trigger in triggers:
        below = np.flatnonzero(np.abs(force[trigger:]) < level)
        longest = max(longest, int(below[0]) if below.size else force.size - trigger)
    return longest / sample_rate_hz


def _impact_windows(
    force: np.ndarray,
    starts: np.ndarray,
    detection: ImpactDetection,
    sample_rate_hz: float,
    timing: tuple[float, float, float | None],
    exponential: tuple[float | None, float],
) -> tuple[tuple[np.ndarray, np.ndarray], float, float]:
    """``((input window, output window), force_window_s, tau_s)`` for the segments.

    ``timing`` is ``(window_s, pre_trigger_s, force_window_s or None)`` and
    ``exponential`` is ``(tau_s or None, end fraction)``.
    """
    window_s, pre_trigger_s, force_window_s = timing
    tau_s, end_fraction = exponential
    n, n_pre = int(round(window_s * sample_rate_hz)), int(round(pre_trigger_s * sample_rate_hz))
    if force_window_s is None:
        pulse_s = _pulse_end_s(force, starts + n_pre, detection.trigger_level, sample_rate_hz)
        force_window_s = max(2 * pulse_s, 5 / sample_rate_hz)
    n_flat = n_pre + int(round(force_window_s * sample_rate_hz))
    if tau_s is None:
        tau_s = (n - n_pre) / sample_rate_hz / math.log(1.0 / end_fraction)
    decay = exponential_window(n, sample_rate_hz, tau_s, n_pre)
    return (force_window(n, n_flat, max(n_flat // 5, 1)) * decay, decay), force_window_s, tau_s


def estimate_frf_impact(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    *,
    window_s: float,
    pre_trigger_s: float = 0.01,
    trigger_fraction: float = 0.1,
    force_window_s: float | None = None,
    exponential_end_fraction: float = 0.01,
    tau_s: float | None = None,
    double_hits: str = "drop",
    force_known: np.ndarray | None = None,
    **options: Any,
) -> FrfEstimate:
    """Averaged H1 over the impacts of a hammer test.

    Parameters
    ----------
    inputs : array_like, shape (1, n_samples)
        Hammer force [N].
    outputs : array_like, shape (n_out, n_samples)
        Responses [output unit], e.g. acceleration [m/s^2].
    sample_rate_hz : float
        Sampling rate [Hz].
    window_s : float
        Segment length per impact [s]; sets the line spacing ``1 / window_s``.
    pre_trigger_s, trigger_fraction
        As :func:`detect_impacts`.
    force_window_s : float, optional
        Length of the force window's flat part after the trigger [s]; default twice the
        longest pulse (time above the trigger level), at least 5 samples. A half-cosine
        taper a fifth as long as pre-trigger plus flat part follows.
    exponential_end_fraction : float
        The exponential window's value at the segment end, which sets
        ``tau = (window_s - pre_trigger_s) / ln(1 / fraction)``; ignored if ``tau_s``.
    tau_s : float, optional
        The exponential window's time constant [s]; ``inf`` for none.
    double_hits : {"drop", "keep", "error"}
        What to do with impacts that have a second hit; always warned and counted.
    force_known : array_like of bool, shape (n_samples,), optional
        Which force samples were recorded (a log that dropped messages). An impact is left
        out (warned, counted) when a force sample is missing near its pulse (from the
        segment start to :data:`PULSE_GUARD_S` after the trigger) or its segment holds a
        run of :data:`HIDDEN_HIT_SAMPLES` or more missing force samples (a hit could hide
        there): its force is then unknown.
    **options
        ``frequency_range_hz``, ``excitation_floor_db``, ``min_coherence`` of
        :func:`~hopperid.frf.estimators.frf_from_spectra`.

    Returns
    -------
    FrfEstimate
        ``exponential_window_tau_s`` is the time constant used.
    """
    x, y = as_input_output(inputs, outputs, sample_rate_hz)
    if x.shape[0] != 1:
        raise IdentificationError(f"a hammer test has one force input; got n_in={x.shape[0]}")
    detection = detect_impacts(
        x[0],
        sample_rate_hz,
        window_s=window_s,
        pre_trigger_s=pre_trigger_s,
        trigger_fraction=trigger_fraction,
    )
    starts, counts = _select_impacts(detection, double_hits)
    if force_known is not None:
        starts, counts = _known_force_impacts(starts, counts, np.asarray(force_known, bool),
                                              int(round(window_s * sample_rate_hz)),
                                              int(round((pre_trigger_s + PULSE_GUARD_S) * sample_rate_hz)))
    if starts.size == 0:
        raise IdentificationError(f"no usable impact in the force record ({counts})")
    timing = (window_s, pre_trigger_s, force_window_s)
    exponential = (tau_s, exponential_end_fraction)
    windows, force_window_s, tau_s = _impact_windows(
        x[0], starts, detection, sample_rate_hz, timing, exponential
    )
    sx, sy = _impact_segments(x, y, starts, windows, sample_rate_hz)
    settings = counts | dict(
        excitation="hammer",
        window_s=window_s,
        pre_trigger_s=pre_trigger_s,
        trigger_fraction=trigger_fraction,
        trigger_level_n=detection.trigger_level,
        force_window_s=force_window_s,
        double_hits=double_hits,
        segment_starts=tuple(int(s) for s in starts),
    )
    if starts.size == 1:
        warn("only 1 impact used: coherence is 1 by construction and H_variance is inf")
    nperseg = dict(nperseg=windows[0].size)
    spectra = average_spectral_matrices(sx, sy, window_name="force+exponential", settings=nperseg)
    tau = float(tau_s) if math.isfinite(tau_s) else None
    return frf_from_spectra(
        spectra, "H1", settings=settings, exponential_window_tau_s=tau, **options
    )
