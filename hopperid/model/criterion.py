"""The one resonance criterion: when a mode is clear of the operating band, when it settles.

Every output that says "clear" or "settles" (``hopperid modes``, the run's margins, report
and review, ``hopperid design`` and its solver) decides it here. The definition
(docs/criterion.md) for a mode of natural frequency ``f = |lambda| / 2 pi`` [Hz] and
damping ratio ``zeta``, an operating band ``LO..HI`` [Hz] and a clearance ``R``:

- **clear**: ``f <= LO (1 - R)`` or ``f >= HI (1 + R)`` (the frequency alone; the
  half-power band ``f (1 +- zeta)`` is not part of it, see docs/criterion.md);
- a rigid-body (``f = 0``) or an overdamped (``zeta >= 1``) mode cannot resonate: clear;
- **settles** (with a settling time ``T``): free vibration decays to 5 % within ``T``,
  ``zeta 2 pi f = -Re(lambda) >= ln 20 / T``.

Each condition is a slack in log units, ``>= 0`` when met: ``log(LO (1 - R) / f)``,
``log(f / (HI (1 + R)))`` and ``log(zeta 2 pi f T / ln 20)``; a mode's clearance slack is
the better side's. The design's constraints and margins are these slacks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.errors import OptionError

#: Free vibration must decay to this fraction within the settling time.
SETTLE_FRACTION = 0.05


@dataclass(frozen=True)
class Criterion:
    """An operating band, the clearance required from it and an optional settling time.

    Attributes
    ----------
    band_hz : (float, float)
        Operating band ``(LO, HI)`` [Hz]; equal edges for one operating frequency.
    clearance : float
        ``R``: separation required as a fraction of the nearest band edge [-].
    settle_s : float or None
        ``T``: free vibration decays to 5 % within it [s]; None: no requirement.
    """

    band_hz: tuple[float, float]
    clearance: float = 0.15
    settle_s: float | None = None

    def __post_init__(self) -> None:
        lo, hi = self.band_hz
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
            raise OptionError(f"operating band {self.band_hz} must be positive and finite, "
                              "LO <= HI [Hz]")
        if not (np.isfinite(self.clearance) and 0 <= self.clearance < 1):
            raise OptionError(f"clearance (--clearance, --required-ratio) {self.clearance:g} "
                              "must be in [0, 1)")
        if self.settle_s is not None and not self.settle_s > 0:
            raise OptionError(f"settling time (--settle-s) {self.settle_s:g} must be > 0 [s]")

    @property
    def below_hz(self) -> float:
        """Highest frequency allowed below the band, ``LO (1 - R)`` [Hz]."""
        return self.band_hz[0] * (1 - self.clearance)

    @property
    def above_hz(self) -> float:
        """Lowest frequency allowed above the band, ``HI (1 + R)`` [Hz]."""
        return self.band_hz[1] * (1 + self.clearance)

    @property
    def decay_rate_1_s(self) -> float:
        """Required ``zeta 2 pi f = -Re(lambda)`` [1/s] (0 without a settling time)."""
        return 0.0 if self.settle_s is None else float(np.log(1 / SETTLE_FRACTION) / self.settle_s)


def _no_resonance(f: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    return ~(f > 0) | (np.nan_to_num(zeta, nan=1.0) >= 1)


#: Columns of :func:`condition_slacks`.
CONDITIONS = ("below", "above", "settle")
_LARGEST = np.finfo(float).max


def condition_slacks(frequency_hz, damping_ratio, criterion: Criterion) -> np.ndarray:
    """Every mode's slack [log units] in each condition of :data:`CONDITIONS` (``>= 0``: met).

    Columns: ``log(LO (1 - R) / f)``, ``log(f / (HI (1 + R)))`` and
    ``log(zeta 2 pi f / (ln 20 / T))`` (``+inf`` without a settling time).

    Parameters
    ----------
    frequency_hz, damping_ratio : array_like, shape (n_modes,)
        Natural frequencies [Hz] and damping ratios [-].
    criterion : Criterion

    Returns
    -------
    ndarray, shape (n_modes, 3)
    """
    f = np.asarray(frequency_hz, float)
    zeta = np.asarray(damping_ratio, float)     # NaN as 0, at most the largest float, >= 0
    zeta = np.where(np.isnan(zeta), 0.0, np.minimum(np.maximum(zeta, 0.0), _LARGEST))
    out = np.empty((*f.shape, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        np.log(criterion.below_hz / f, out=out[..., 0])
        np.log(f / criterion.above_hz, out=out[..., 1])
        if criterion.settle_s is None:
            out[..., 2] = np.inf
        else:
            np.log(zeta * 2 * np.pi * f / criterion.decay_rate_1_s, out=out[..., 2])
    return out


def clearance_slack(frequency_hz, damping_ratio, criterion: Criterion) -> np.ndarray:
    """Clearance slack of every mode [log units]: the better side's; ``+inf`` for a mode
    that cannot resonate (rigid-body or overdamped). Shape (n_modes,) (the inputs' shape:
    (k, n_modes) for ``k`` systems)."""
    s = condition_slacks(frequency_hz, damping_ratio, criterion)
    f, zeta = np.asarray(frequency_hz, float), np.asarray(damping_ratio, float)
    return np.where(_no_resonance(f, zeta), np.inf, np.maximum(s[..., 0], s[..., 1]))


def settle_slack(frequency_hz, damping_ratio, criterion: Criterion) -> np.ndarray:
    """Settling slack of every mode ``log(zeta 2 pi f / (ln 20 / T))`` [log units]; ``+inf``
    without a settling time and for a rigid-body mode (nothing vibrates). Shape (n_modes,)
    (the inputs' shape)."""
    f = np.asarray(frequency_hz, float)
    slack = condition_slacks(f, damping_ratio, criterion)[..., 2]
    return np.where(~(f > 0), np.inf, np.nan_to_num(slack, nan=-np.inf))


@dataclass(frozen=True)
class Verdict:
    """One mode against a :class:`Criterion` (also named ``Margin``).

    Attributes
    ----------
    mode : int
        1-based mode number.
    frequency_hz, damping_ratio : float
        [Hz], [-].
    decay_rate_1_s : float
        ``zeta 2 pi f`` [1/s].
    margin_hz : float
        Distance to the nearest band edge [Hz]; 0 inside the band.
    margin_ratio : float
        ``margin_hz`` over that edge's frequency [-].
    side : {"below", "above", "inside"}
    clearance_slack, settle_slack : float
        [log units], ``>= 0`` when met (:func:`clearance_slack`, :func:`settle_slack`).
    clear, settles : bool
    statement : str
        The plain-language verdict.
    """

    mode: int
    frequency_hz: float
    damping_ratio: float
    decay_rate_1_s: float
    margin_hz: float
    margin_ratio: float
    side: str
    clearance_slack: float
    settle_slack: float
    clear: bool
    settles: bool
    statement: str


def _statement(k: int, f: float, zeta: float, side: str, margin: float, ratio: float,
               clear: bool, criterion: Criterion) -> str:
    lo, hi = criterion.band_hz
    label = f"{lo:.2f} Hz" if lo == hi else f"{lo:.2f}-{hi:.2f} Hz"
    what = "frequency" if lo == hi else "band"
    if not f > 0 or zeta >= 1:
        kind = "a rigid-body mode" if not f > 0 else f"overdamped (damping ratio {zeta:.2f})"
        return f"mode {k} at {f:.2f} Hz is {kind}: no resonance"
    if side == "inside":
        return f"mode {k} at {f:.2f} Hz is inside the operating band {label}: RESONANCE"
    return (f"mode {k} at {f:.2f} Hz is {margin:.2f} Hz ({100 * ratio:.1f} %) {side} the "
            f"operating {what} {label}: {'clear' if clear else 'TOO CLOSE'}")


def _settle_statement(rate: float, settles: bool, criterion: Criterion) -> str:
    if criterion.settle_s is None:
        return ""
    need = criterion.decay_rate_1_s
    return (f"; decays at {rate:.2f} 1/s, " + ("settles" if settles else "TOO SLOW") +
            f" (needs >= {need:.2f} 1/s to reach 5 % in {criterion.settle_s:g} s)")


def judge(frequency_hz, damping_ratio, criterion: Criterion) -> tuple[Verdict, ...]:
    """Every mode's verdict: clear of the band, settling in time (module docstring).

    Parameters
    ----------
    frequency_hz, damping_ratio : array_like, shape (n_modes,)
        Natural frequencies ``|lambda| / 2 pi`` [Hz] and damping ratios [-].
    criterion : Criterion

    Returns
    -------
    tuple of Verdict
        One per mode, in the order given.
    """
    f = np.asarray(frequency_hz, float)
    zeta = np.asarray(damping_ratio, float)
    clear_s = clearance_slack(f, zeta, criterion)
    settle_s = settle_slack(f, zeta, criterion)
    lo, hi = criterion.band_hz
    out = []
    for k in range(len(f)):
        side = "below" if f[k] < lo else "above" if f[k] > hi else "inside"
        edge = lo if side == "below" else hi
        margin = 0.0 if side == "inside" else abs(float(f[k]) - edge)
        rate = float(np.nan_to_num(zeta[k], nan=0.0) * 2 * np.pi * f[k])
        clear, settles = bool(clear_s[k] >= 0), bool(settle_s[k] >= 0)
        text = _statement(k + 1, float(f[k]), float(zeta[k]), side, margin, margin / edge,
                          clear, criterion) + _settle_statement(rate, settles, criterion)
        out.append(Verdict(k + 1, float(f[k]), float(zeta[k]), rate, margin, margin / edge,
                           side, float(clear_s[k]), float(settle_s[k]), clear, settles, text))
    return tuple(out)
