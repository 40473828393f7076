"""Input validation and diagnostics shared by the FRF estimators.

Every check names the argument, the channel and the place, so that a message read alone
says what is wrong.
"""

from __future__ import annotations

import os
import sys
import warnings

import numpy as np

from hopperid.errors import IdentificationError, SignalError
from hopperid.findings import LOW_COHERENCE, Finding, FindingWarning

#: How many bands a warning or error message lists before it says "and N more".
MAX_BANDS_LISTED = 4

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def warn(message: str | Warning) -> None:
    """``warnings.warn`` pointing at the first caller outside ``hopperid/frf``, however
    deep inside the stage the warning arises (the stacklevel rule, made exact)."""
    frame, level = sys._getframe(0), 1
    while frame is not None and os.path.dirname(os.path.abspath(frame.f_code.co_filename)) == _PACKAGE_DIR:
        frame, level = frame.f_back, level + 1
    warnings.warn(message, stacklevel=level)


def as_signals(values: np.ndarray, name: str) -> np.ndarray:
    """Return ``values`` as a float array ``[channel, sample]`` after checking it.

    A 1-D array is taken as one channel. Raises :class:`SignalError` for other shapes, an
    empty record or a non-finite sample (naming the channel and sample index).
    """
    array = np.asarray(values, dtype=float)
    if array.ndim == 1:
        array = array[np.newaxis, :]
    if array.ndim != 2:
        raise SignalError(f"{name} must be [channel, sample]; got {array.ndim} dimensions")
    if array.shape[0] == 0 or array.shape[1] == 0:
        raise SignalError(f"{name} is empty: shape {array.shape}")
    bad = ~np.isfinite(array)
    if bad.any():
        channel, sample = np.argwhere(bad)[0]
        kind = "NaN" if np.isnan(array[channel, sample]) else "an infinite value"
        raise SignalError(
            f"{name}[{channel}] contains {kind} at sample {sample} "
            f"({int(bad[channel].sum())} non-finite samples in that channel)"
        )
    return array


def as_input_output(
    inputs: np.ndarray, outputs: np.ndarray, sample_rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Check a pair of records and the sample rate; return ``(inputs, outputs)`` as 2-D."""
    if not np.isfinite(sample_rate_hz) or sample_rate_hz <= 0:
        raise SignalError(f"{sample_rate_hz=} must be a positive, finite number [Hz]")
    x = as_signals(inputs, "inputs")
    y = as_signals(outputs, "outputs")
    if x.shape[1] != y.shape[1]:
        raise SignalError(
            f"inputs and outputs differ in length: inputs has {x.shape[1]} samples, "
            f"outputs has {y.shape[1]}"
        )
    return x, y


def contiguous_bands(frequency_hz: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Return ``[(f_start, f_stop), ...]`` [Hz] of the runs of ``True`` in ``mask``."""
    padded = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [
        (float(frequency_hz[a]), float(frequency_hz[b - 1]))
        for a, b in zip(edges[::2], edges[1::2])
    ]


def describe_bands(bands: list[tuple[float, float]]) -> str:
    """Return ``"2.00-3.50 Hz, 7.00 Hz"``; past :data:`MAX_BANDS_LISTED` bands, the first
    ones, how many are left out, and the last one."""
    parts = [f"{a:.2f} Hz" if a == b else f"{a:.2f}-{b:.2f} Hz" for a, b in bands]
    if len(parts) <= MAX_BANDS_LISTED:
        return ", ".join(parts)
    head = parts[: MAX_BANDS_LISTED - 1]
    return ", ".join(head) + f", ... ({len(parts) - len(head) - 1} more bands) ..., " + parts[-1]


def band_mask(
    frequency_hz: np.ndarray,
    frequency_range_hz: tuple[float, float] | None,
    *,
    where: str = "",
    name: str = "frequency_range_hz",
    min_lines: int = 0,
    error: type[Exception] = SignalError,
) -> np.ndarray:
    """Return the lines inside ``frequency_range_hz`` (all lines when it is ``None``).

    The one band mask of hopperid (the FRF estimators', the modal estimators' through
    :func:`hopperid.modal._checks.band_mask`, the universal files' identification).

    Parameters
    ----------
    frequency_hz : ndarray
        Frequency lines [Hz].
    frequency_range_hz : (float, float) or None
        The band ``(low, high)`` [Hz], ``0 <= low < high``; lines ``low <= f <= high``.
    where, name : str
        The function and the argument the messages name (``"plscf_poles: band_hz=..."``).
    min_lines : int
        The fewest lines the band must hold.
    error : type of Exception
        What is raised for a bad band (the caller's stage's error).
    """
    if frequency_range_hz is None:
        return np.ones(np.shape(frequency_hz), dtype=bool)
    low, high = (float(b) for b in frequency_range_hz)
    said = f"{where + ': ' if where else ''}{name}={frequency_range_hz}"
    if not 0.0 <= low < high:
        raise error(f"{said} must satisfy 0 <= low < high [Hz]")
    mask = (frequency_hz >= low) & (frequency_hz <= high)
    if np.count_nonzero(mask) < min_lines:
        raise error(f"{said} holds {int(np.count_nonzero(mask))} lines, need >= {min_lines}")
    return mask


def check_excitation(
    frequency_hz: np.ndarray,
    unexcited: np.ndarray,
    frequency_range_hz: tuple[float, float] | None,
    floor_db: float,
) -> None:
    """Raise inside the requested band, warn outside it, naming the unexcited bands.

    Raises
    ------
    IdentificationError
        When ``frequency_range_hz`` is given and lines inside it carry no excitation.
    """
    if not unexcited.any():
        return
    if frequency_range_hz is not None:
        inside = unexcited & band_mask(frequency_hz, frequency_range_hz)
        if inside.any():
            raise IdentificationError(
                f"no excitation energy (input power below {floor_db} dB of its peak) in "
                f"{describe_bands(contiguous_bands(frequency_hz, inside))}, inside "
                f"frequency_range_hz={frequency_range_hz}"
            )
        return
    warn(
        f"no excitation energy (input power below {floor_db} dB of its peak) in "
        f"{describe_bands(contiguous_bands(frequency_hz, unexcited))}; H there is set to 0 "
        "with infinite H_variance"
    )


def warn_low_coherence(
    frequency_hz: np.ndarray, coherence: np.ndarray, excited: np.ndarray, min_coherence: float
) -> None:
    """Warn, per output, where the multiple coherence on excited lines is below the limit
    (a :data:`~hopperid.findings.LOW_COHERENCE` finding of the output)."""
    for output, gamma2 in enumerate(coherence):
        low = excited & (gamma2 < min_coherence)
        if low.any():
            bands = contiguous_bands(frequency_hz, low)
            warn(FindingWarning(Finding(
                LOW_COHERENCE, f"coherence below {min_coherence} on {int(low.sum())} lines, "
                f"at {describe_bands(bands)}", channel=output,
                band_hz=tuple((float(a), float(b)) for a, b in bands),
                values={"min_coherence": float(min_coherence), "lines": int(low.sum())})))
