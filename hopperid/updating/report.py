"""FRF error, modal comparison and the plain-language verdict of an update.

FRF error in dB
---------------
``e = 20 log10 |H_model / H_meas|`` on every fitted line, channel and reference; the error
of a test is the coherence-weighted rms ``sqrt(sum w e^2 / sum w)``, with ``w`` the
multiple coherence of the channel (or, without a coherence, the SNR weight
``|H|^2 / (|H|^2 + 2 sigma^2)``) and ``w = 0`` where a line carries no information. The
overall error pools every test's lines the same way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.model.assignment import assignment
from hopperid.model.lagrange import LinearModel
from hopperid.model.modes import Margin, modal_analysis, resonance_margins
from hopperid.updating.diagnosis import S2_FAR
from hopperid.updating.problem import UpdateProblem, predictions


def frf_error_db(problem: UpdateProblem, theta: np.ndarray) -> dict[str, float]:
    """Coherence-weighted rms of ``20 log10 |H_model / H_meas|`` [dB], per test and "all".

    Both magnitudes are floored at the line's noise std ``sigma`` (``20 log10(max(|h|,
    sigma) / max(|H|, sigma))``), so a line that only holds noise scores about 0 dB whatever
    the model predicts there, and every line with data is scored the same way before and
    after an update.

    Parameters
    ----------
    problem, theta
        As in :func:`hopperid.updating.problem.frf_residuals`.
    """
    out, num, den = {}, 0.0, 0.0
    for arrays, (h, _, _) in zip(problem.tests, predictions(problem, theta)):
        ok = arrays.weight > 0
        sigma = 1.0 / np.where(ok, arrays.weight, 1.0)
        e = np.zeros(h.shape)
        e[ok] = 20.0 * np.log10(np.maximum(np.abs(h), sigma)[ok]
                                / np.maximum(np.abs(arrays.H), sigma)[ok])
        w = np.where(ok, arrays.coherence, 0.0)
        a, b = float(np.sum(w * e ** 2)), float(np.sum(w))
        out[arrays.name] = float(np.sqrt(a / b)) if b > 0 else float("nan")
        num, den = num + a, den + b
    out["all"] = float(np.sqrt(num / den)) if den > 0 else float("nan")
    return out


@dataclass(frozen=True)
class ModeChange:
    """One mode before and after the update (paired by MAC of the undamped shapes).

    Attributes
    ----------
    index : int
        Mode number of the updated model, from 1.
    frequency_before_hz, frequency_after_hz : float
    damping_before, damping_after : float
        Damping ratios.
    mac : float
        MAC of the shapes before and after.
    index_before : int
        Number of the starting model's mode it pairs with, from 1.
    """

    index: int
    frequency_before_hz: float
    frequency_after_hz: float
    damping_before: float
    damping_after: float
    mac: float
    index_before: int


def compare_modes(before: LinearModel, after: LinearModel) -> tuple[ModeChange, ...]:
    """Modes of the starting and the updated model, paired by MAC."""
    from hopperid.modal.indicators import mac

    mb, ma = modal_analysis(before), modal_analysis(after)
    m = mac(ma.shapes, mb.shapes)
    _, cols = assignment(-m)
    return tuple(ModeChange(k + 1, float(mb.frequency_hz[c]), float(ma.frequency_hz[k]),
                            float(mb.damping_ratio[c]), float(ma.damping_ratio[k]),
                            float(m[k, c]), int(c) + 1) for k, c in enumerate(cols))


def margins_of(lm: LinearModel, band_hz: tuple[float, float],
               required_ratio: float) -> tuple[Margin, ...]:
    """Resonance margins of ``lm``'s modes to the operating band."""
    modes = modal_analysis(lm)
    return resonance_margins(modes.frequency_hz, modes.damping_ratio, band_hz, required_ratio)


def _margin_sentence(margins: Sequence[Margin], band_hz: tuple[float, float]) -> str:
    lo, hi = band_hz
    band = f"frequency {lo:.2f} Hz" if lo == hi else f"band {lo:.2f}-{hi:.2f} Hz"
    nearest = min(margins, key=lambda m: m.margin_ratio)
    close = [m for m in margins if not m.clear]
    if not close:
        return (f"With the updated model the operating {band} is clear of resonance; "
                f"nearest to it, {nearest.statement}.")
    return (f"With the updated model the operating {band} is NOT clear of resonance: "
            + "; ".join(m.statement for m in close) + ".")


def verdict(converged: bool, message: str, stats: Mapping[str, float],
            determined: Sequence[str], undetermined: str, margins: Sequence[Margin],
            band_hz: tuple[float, float]) -> str:
    """One paragraph: did the fit work, what is determined, and is the band clear."""
    if not converged:
        return (f"The update FAILED ({message}); the nominal model is kept. "
                + _margin_sentence(margins, band_hz).replace("updated", "nominal"))
    s2 = stats["residual_variance"]
    n = int(stats["iterations"])
    message = message[:1].lower() + message[1:]
    text = (f"The update converged ({message}) in {n} iteration{'' if n == 1 else 's'}: "
            f"FRF error {stats['error_before_db']:.2f} dB -> {stats['error_after_db']:.2f} dB, "
            f"residual variance s^2 = {s2:.3g} over {int(stats['n_residuals'])} residuals. ")
    if s2 > S2_FAR:
        text += ("s^2 is well above 1: the model does not explain the data to within the "
                 f"noise, so the standard deviations are widened to at least sqrt(s^2) = "
                 f"{np.sqrt(s2):.3g} times the fit's (what the residuals say the errors "
                 "are). ")
    text += (f"Determined: {', '.join(determined) if determined else 'none'}. "
             f"{undetermined} ")
    return text + _margin_sentence(margins, band_hz)


def parameter_table(rows: Mapping[str, tuple[float, float, float]]) -> str:
    """Text table of ``{name: (initial, value, std)}``."""
    lines = [f"{'parameter':<16} {'initial':>12} {'updated':>12} {'std':>10} {'change':>8}"]
    for name, (initial, value, std) in rows.items():
        std_text = "undeterm." if not np.isfinite(std) else f"{std:10.4g}"
        lines.append(f"{name:<16} {initial:12.6g} {value:12.6g} {std_text:>10} "
                     f"{100 * (value / initial - 1):+7.2f}%")
    return "\n".join(lines)


def mode_table(changes: Sequence[ModeChange], margins: Sequence[Margin]) -> str:
    """Text table of the modes before and after with the margins of the updated model."""
    lines = [f"{'mode':>4} {'f0 [Hz]':>8} {'f [Hz]':>8} {'zeta0 %':>8} {'zeta %':>7} "
             f"{'MAC':>5}  margin"]
    for c, m in zip(changes, margins):
        lines.append(f"{c.index:>4} {c.frequency_before_hz:8.3f} {c.frequency_after_hz:8.3f} "
                     f"{100 * c.damping_before:8.2f} {100 * c.damping_after:7.2f} "
                     f"{c.mac:5.3f}  {m.statement}")
    return "\n".join(lines)
