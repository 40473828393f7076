"""Checks of one test's record and FRF before the modal fit, with the cause in the user's
terms: the band against the record's length and sampling (Nyquist, the anti-alias
passband), the FRF lines the model orders need, an FRF variance that cannot weigh the fit.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.formatting import plural
from hopperid.frf import FrfEstimate
from hopperid.frf._checks import band_mask
from hopperid.measurement.frfs import stabilized_variance
from hopperid.measurement.measurement import Measurement
from hopperid.modal.peak import suggested_max_order
from hopperid.settings import LOWEST_ORDER


#: Fewest FRF lines in the band the modal fit takes (``modal._checks.band_mask``'s default).
MIN_LINES = 8


def band_lines(frequency_hz: np.ndarray, band_hz: tuple[float, float]) -> np.ndarray:
    """The FRF's lines in the band (:func:`hopperid.frf._checks.band_mask`)."""
    return band_mask(np.asarray(frequency_hz), band_hz, name="band_hz",
                     error=IdentificationError)


def supported_orders(frequency_hz: np.ndarray, band_hz: tuple[float, float],
                     orders: Sequence[int]) -> list[int]:
    """The ``orders`` that the FRF's lines in the band can determine (order n needs n + 1
    lines: a stepped sine has a line per step, far fewer than a spectrum)."""
    n_lines = int(np.count_nonzero(band_lines(frequency_hz, band_hz)))
    kept = [int(n) for n in orders if int(n) < n_lines]
    if not kept or n_lines < MIN_LINES:
        raise IdentificationError(
            f"the FRF has {n_lines} lines in the band {band_hz[0]:g}-{band_hz[1]:g} Hz: too "
            f"few for the model orders {min(orders)}-{max(orders)} (order n needs n + 1 lines, "
            f"the fit {MIN_LINES} at least): widen the band or lengthen the record")
    return kept


def sized_orders(frequency_hz: np.ndarray, H: np.ndarray, band_hz: tuple[float, float]
                 ) -> range:
    """The model orders of a test whose user gave none: from :data:`LOWEST_ORDER` to
    12 per resonance peak of the band's summed power and reference, 60 at least and 120
    at most (:func:`hopperid.modal.peak.suggested_max_order`, the universal files' rule);
    :func:`supported_orders` then keeps those the band's lines can determine.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    H : ndarray, shape (n_out, n_in, n_f)
        FRFs ``H[output, input, frequency]``.
    band_hz : (float, float)
        Identification band [Hz].
    """
    lines = band_lines(frequency_hz, band_hz)
    return range(LOWEST_ORDER, suggested_max_order(np.asarray(H)[:, :, lines]) + 1)


def check_variance(estimate: FrfEstimate, m: Measurement, band_hz: tuple[float, float]) -> None:
    """Refuse an FRF whose variance in the band is zero or not finite, naming the channels
    and the likely cause (the modal fit weights every line by it).

    Raises
    ------
    IdentificationError
        Naming the channels (a channel that does not respond, a record too short for
        the estimator: a hammer test of one impact, a stream that ends early).
    """
    lines = band_lines(estimate.frequency_hz, band_hz)
    var = stabilized_variance(estimate)[:, :, lines]        # the weights of the pLSCF fit
    bad = ~np.all(np.isfinite(var) & (var > 0), axis=(1, 2))
    if not bad.any():
        return
    names = [m.channel_names[k] for k in np.flatnonzero(bad)]
    cause = (_unaveraged(estimate, m) if bad.all() else
             f"{', '.join(names)} do not respond (a dead or stuck axis?)")
    raise IdentificationError(
        f"the FRF variance in {band_hz[0]:g}-{band_hz[1]:g} Hz is zero or not finite: {cause}")


def _unaveraged(estimate: FrfEstimate, m: Measurement) -> str:
    """Why no channel's FRF has a variance: what was averaged, over what record."""
    length = m.time_s.size / m.sample_rate_hz
    what = "impact" if estimate.settings.get("excitation") == "hammer" else "average"
    text = (f"the estimate has {plural(estimate.n_averages, what)} over the {length:.3g} s "
            f"analysed; its variance needs two or more")
    if estimate.settings.get("excitation") == "hammer":
        text += " (a hammer test of one impact, or impacts too close to the record's end)"
    if m.common_span:
        text += ("; the streams were cut to the span they all cover: one ends early or "
                 "starts late (see the time-base warning)")
    return text


#: A record must span this many periods of the band's lowest frequency.
MIN_PERIODS = 5.0


#: The highest usable frequency of a record, as a fraction of its sampling rate: the
#: anti-alias filter's passband (the 2.56 of analysers; the virtual rig's DAQ: 0.4).
USABLE_FRACTION = 0.4


def usable_band(m: Measurement, band_hz: tuple[float, float]) -> tuple[float, float]:
    """``band_hz`` checked against the record: its length (:func:`check_record_length`)
    and its sampling. Above the Nyquist frequency there is no FRF (its lines would be
    aliases, their modes invented): refused. Between the anti-alias passband
    (``USABLE_FRACTION`` x the rate) and Nyquist the filter shapes the data: the band is
    cut to the passband, with a warning.

    Raises
    ------
    IdentificationError
        Naming the band and the record's Nyquist frequency [Hz].
    """
    check_record_length(m, band_hz)
    nyquist, passband = 0.5 * m.sample_rate_hz, USABLE_FRACTION * m.sample_rate_hz
    low, high = float(band_hz[0]), float(band_hz[1])
    if high > nyquist:
        unit = (f"; a sampling rate of {m.sample_rate_hz:g} Hz is what a time column in ms "
                "read as s gives: check the time's unit" if 1000 * passband >= high else "")
        raise IdentificationError(
            f"the band {low:g}-{high:g} Hz reaches above the Nyquist frequency {nyquist:g} Hz "
            f"of the record (sampled at {m.sample_rate_hz:g} Hz): give a band up to "
            f"{passband:g} Hz (--band, [frf] band_hz){unit}")
    if high <= passband:
        return low, high
    if low >= passband:
        raise IdentificationError(
            f"the band {low:g}-{high:g} Hz lies above the anti-alias passband {passband:g} Hz "
            f"of the record (sampled at {m.sample_rate_hz:g} Hz)")
    warnings.warn(f"the band {low:g}-{high:g} Hz is cut to {low:g}-{passband:g} Hz: above "
                  f"{USABLE_FRACTION:g} x the sampling rate {m.sample_rate_hz:g} Hz the "
                  "anti-alias filter shapes the record", stacklevel=2)
    return low, passband


def check_record_length(m: Measurement, band_hz: tuple[float, float]) -> None:
    """Refuse a record too short to estimate FRFs down to the band's lower edge.

    Raises
    ------
    IdentificationError
        Naming the log, its length [s] and the length needed.
    """
    n = m.time_s.size
    length = n / m.sample_rate_hz if n and m.sample_rate_hz > 0 else 0.0
    low = max(float(band_hz[0]), 1.0)
    if n < 64 or length < MIN_PERIODS / low:
        raise IdentificationError(
            f"the record is {length:.3g} s long ({n} samples): FRFs down to {low:g} Hz need "
            f"at least {MIN_PERIODS / low:.3g} s ({MIN_PERIODS:g} periods of the band's "
            "lowest frequency)")


#: Identified / paired model frequency beyond this factor (median over the pairs, either
#: way) questions the model file: its units or its form.
MODEL_SCALE_FACTOR = 2.0


def model_scale_warnings(pairs: Sequence[tuple[float, float]], model: str) -> list[str]:
    """One warning when the identified modes are ``MODEL_SCALE_FACTOR`` times the
    frequencies of the model modes they pair with (by shape) or more, either way, as the
    median over the pairs: a unit of the model file ``model`` (a mass in g, a stiffness in
    kN/m moves every frequency by sqrt(1000) = 31.6), or a model far from the structure.

    Parameters
    ----------
    pairs : sequence of (float, float)
        (identified, paired model) natural frequency [Hz] of each pair; may be empty.
    model : str
        The model file, named in the warning.
    """
    f, fm = np.asarray(pairs, float).reshape(-1, 2).T
    ok = np.isfinite(f) & np.isfinite(fm) & (fm > 0)
    if not ok.any():
        return []
    ratio = float(np.median(f[ok] / fm[ok]))
    if 1 / MODEL_SCALE_FACTOR <= ratio <= MODEL_SCALE_FACTOR:
        return []
    return [f"{model}: the identified modes are {ratio:.3g} x the frequencies of the model "
            f"modes they pair with by shape (median over {plural(int(ok.sum()), 'pair')}): "
            "the model file's units are likely wrong (a mass in g, or a stiffness in kN/m, "
            "moves every frequency by 31.6 x), or the model is far from the structure; the "
            "pairing, and an update from this model, are not to be trusted"]
