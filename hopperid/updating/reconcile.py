"""Gross-error detection and the model-discrepancy term of an update.

After a fit, the noise-normalised residuals of each channel are pooled in frequency blocks
(``block_hz`` wide): ``c_b = mean |r|^2 / 2`` over the block's lines and references, about
1 where the model explains the data to within the noise. A block is a *gross error* when
``c_b`` exceeds ``threshold`` times both the median block of its test and the median of
the other channels in the same block (and the chi-square 99.9 % point): the channel
disagrees with the model far beyond its neighbours and the other channels there. A misfit
that most channels share in a band is the model's, not a sensor's, and is not left out. Flagged blocks of a channel merge into one band (gaps of up to two blocks
close); a channel flagged over most of the band (``whole_share``) is left out whole, in
every test. A block must also be
off by more than ``RELATIVE`` (5 %) rms relative to the model, and the model must predict
more than the noise there, so a lightly damped peak whose residuals are large only because
its noise is small, or a channel the test does not excite, is not taken for a fault. The
channels are peeled one a round (the worst first, then a refit). Each exclusion says
what the misfit looks like, from the ratio measured / model on the channel
(:attr:`Exclusion.kind`): a resonance the model does not have (a peak of ``|ratio|``), a
sensor fault (the whole channel reads one real factor beyond its calibration, or its
sign flipped, alike in every test: a sensor reads alike in every test, a model's misfit
does not) or a misfit.

The discrepancy term: on the lines kept, each test's channel gets the variance model
``sigma_eff^2 = kappa sigma^2 + epsilon^2 |H_model|^2`` (``kappa >= 1`` scales the
estimated noise variance, ``epsilon`` is a relative error floor), fitted to the squared
residuals by weighted non-negative least squares; the fit is then repeated with these
weights (iteratively reweighted least squares).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from hopperid.updating import nuisance as nz
from hopperid.updating.chi2 import chi2_isf_even
from hopperid.updating.problem import UpdateProblem, predicted

#: Width of the residual blocks [Hz].
BLOCK_HZ = 1.0
#: A block is gross when its mean chi-square exceeds this times the test's median block
#: and its rms relative misfit ``|H_model - H| / |H_model|`` exceeds RELATIVE.
THRESHOLD = 10.0
RELATIVE = 0.05
#: Channels left out automatically at most (more is the model's misfit, not sensors').
MAX_CHANNELS = 2
USER = "set by the user"
#: What an exclusion's misfit is (:attr:`Exclusion.kind`).
KINDS = ("sensor-gain", "sensor-sign", "local-resonance", "misfit", "user")
SENSOR_FAULTS = ("sensor-gain", "sensor-sign")
#: A ratio measured / model is constant when its weighted rms spread about its mean is
#: below this share of the mean's magnitude.
FLAT = 0.25
#: Evaluations of the first (noise-weighted) fit before the first detection.
FIRST_EVALUATIONS = 25


@dataclass(frozen=True)
class Exclusion:
    """A channel and band left out of the fit.

    Attributes
    ----------
    test : str
        The test's name, or ``"*"`` for every test.
    channel : str
    band_hz : (float, float)
        Lines ``lo <= f <= hi`` are left out [Hz].
    reason : str
        What the residuals look like there, or "set by the user".
    peak_hz : float
        Where the misfit is largest [Hz] (nan if set by the user).
    excess : float
        Mean squared residual over the band relative to the test's typical one.
    kind : str
        What the misfit is (one of :data:`KINDS`): ``"sensor-gain"`` (the channel reads a
        constant factor off its sensitivity), ``"sensor-sign"`` (it reads with its sign
        flipped), ``"local-resonance"`` (a resonance under the sensor the model does not
        have), ``"misfit"`` (none of these) or ``"user"``.
    factor : float
        The constant factor (measured over model) of a sensor fault (nan otherwise).
    """

    test: str
    channel: str
    band_hz: tuple[float, float]
    reason: str
    peak_hz: float = float("nan")
    excess: float = float("nan")
    kind: str = "user"
    factor: float = float("nan")

    @property
    def sensor_fault(self) -> bool:
        """The channel's own sensor reads wrong (a gain or a sign)."""
        return self.kind in SENSOR_FAULTS

    @property
    def label(self) -> str:
        """``"s4.z (whole channel, every test)"`` or ``"s4.z 26.0-45.0 Hz of <test>"``."""
        lo, hi = self.band_hz
        test = "every test" if self.test == "*" else self.test.split(":")[-1]
        if lo <= 0 and not np.isfinite(hi):
            return f"{self.channel} (whole channel, {test})"
        return f"{self.channel} {lo:.1f}-{hi:.1f} Hz of {test}"


@dataclass(frozen=True)
class Discrepancy:
    """The variance model of one test's channel: ``kappa sigma^2 + epsilon^2 |H|^2``."""

    test: str
    channel: str
    noise_scale: float
    relative_floor: float


def _chi2_lines(problem: UpdateProblem, theta: np.ndarray,
                h: list[np.ndarray] | None = None) -> list[np.ndarray]:
    """``|r|^2 / 2`` per line and channel (mean over references), per test, (n_f, n_ch);
    ``h``: the predictions at ``theta`` when already computed."""
    out = []
    for arrays, hk in zip(problem.tests, predicted(problem, theta) if h is None else h):
        z = arrays.weight * (hk - arrays.H)
        out.append(np.mean(np.abs(z) ** 2, axis=2) / 2)
    return out


def _blocks(f: np.ndarray, band: tuple[float, float], block_hz: float) -> np.ndarray:
    """Block number of each line. A partial block at the band's top (e.g. the single line
    at 45 Hz of a 2-45 Hz band in 1 Hz blocks) joins the block below it: one line's
    residual is no evidence of a fault, and at a sweep's end it carries the most leakage."""
    full = max(int(np.floor((band[1] - band[0]) / block_hz + 1e-9)), 1)
    return np.minimum(np.floor((f - band[0]) / block_hz).astype(int), full - 1)


def _runs(flags: np.ndarray, gap: int = 2) -> list[tuple[int, int]]:
    """Runs of True blocks (first, last), closing gaps of up to ``gap`` blocks."""
    idx = np.flatnonzero(flags)
    runs: list[list[int]] = []
    for i in idx:
        if runs and i - runs[-1][1] <= gap + 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return [(a, b) for a, b in runs]


def _sdof_shares(omega: np.ndarray, ratio: np.ndarray, weight: np.ndarray, fn: np.ndarray,
                 zeta: float, total: float) -> np.ndarray:
    """Share of the weighted variance of ``ratio`` that ``g T(f; f_n, zeta)`` explains, for
    each ``f_n`` in ``fn`` [Hz] (``g`` the weighted least-squares gain of each).

    With ``c = w^2 - omega^2``, ``b = 2 zeta w omega`` and ``d = 1 / (c^2 + b^2)``,
    ``T = 1 + omega^2 / (c + i b)``, so ``conj(T) = 1 + omega^2 (c + i b) d`` and
    ``|T|^2 = 1 + 2 omega^2 c d + omega^4 d``; the misfit is
    ``sum w |r|^2 - |sum w conj(T) r|^2 / sum w |T|^2`` (the least-squares identity). The
    sums over the lines are then products of ``c d``, ``b d`` and ``d`` with fixed vectors.
    """
    w = 2 * np.pi * fn[:, None]                                 # (n_fn, 1) [rad/s]
    c = w * w - omega * omega                                   # (n_fn, n_f)
    b = w * (2 * zeta * omega)
    d = 1.0 / (c * c + b * b)
    w2 = weight * omega * omega
    wr2 = w2 * ratio
    fixed = np.stack([wr2.real, wr2.imag, w2], axis=1)          # (n_f, 3)
    cd, bd = (c * d) @ fixed, (b * d) @ fixed[:, :2]
    wr = weight * ratio
    g_re = wr.real.sum() + cd[:, 0] - bd[:, 1]                  # sum w conj(T) r
    g_im = wr.imag.sum() + cd[:, 1] + bd[:, 0]
    t2 = weight.sum() + 2 * cd[:, 2] + d @ (w2 * omega * omega)  # sum w |T|^2
    misfit = float(weight @ (ratio.real ** 2 + ratio.imag ** 2)) - (g_re ** 2 + g_im ** 2) / t2
    return 1.0 - misfit / max(total, 1e-300)


#: Grid points times lines :func:`local_resonance` evaluates at once: its temporaries (128
#: kB each) stay in the cache (measured: 2-4x faster than blocks of 1 MB).
BLOCK_ELEMENTS = 16384


def local_resonance(f: np.ndarray, ratio: np.ndarray, weight: np.ndarray
                    ) -> tuple[float, float, float]:
    """Best base-excited SDOF ``g T(f; f_n, zeta)`` through ``ratio = measured / model``
    (weighted least squares over a grid of ``f_n`` in the band and ``zeta``, ``g``
    linear): returns ``(f_n [Hz], zeta, share of the weighted variance it explains)``,
    ``(nan, nan, 0)`` when no grid point explains any of it."""
    omega = 2 * np.pi * f
    total = float(np.sum(weight * np.abs(ratio - np.sum(weight * ratio) / np.sum(weight)) ** 2))
    grid = np.linspace(f[0], f[-1], min(400, 4 * len(f)))
    block = max(1, BLOCK_ELEMENTS // len(f))
    zetas = (0.005, 0.01, 0.02, 0.05, 0.1)
    shares = np.array([np.concatenate([_sdof_shares(omega, ratio, weight, grid[k:k + block],
                                                    zeta, total)
                                       for k in range(0, len(grid), block)])
                       for zeta in zetas])                          # (zeta, f_n)
    shares = np.where(np.isnan(shares), -np.inf, shares)
    best = int(np.argmax(shares))               # the first of equal shares, as zeta, f_n run
    z, k = divmod(best, len(grid))
    if not shares[z, k] > 0.0:
        return float("nan"), float("nan"), 0.0
    return float(grid[k]), zetas[z], float(shares[z, k])


@dataclass(frozen=True)
class Description:
    """What the misfit of one channel in one band looks like (:func:`describe`)."""

    reason: str
    peak_hz: float
    kind: str
    factor: float = float("nan")


def constant_factor(ratio: np.ndarray, weight: np.ndarray) -> tuple[complex, float]:
    """The weighted mean ``g`` of ``ratio`` and its rms spread about it relative to ``|g|``."""
    g = complex(np.sum(weight * ratio) / max(float(np.sum(weight)), 1e-300))
    spread = float(np.sqrt(np.sum(weight * np.abs(ratio - g) ** 2)
                           / max(float(np.sum(weight)), 1e-300)))
    return g, spread / max(abs(g), 1e-300)


def describe(channel: str, f: np.ndarray, ratio: np.ndarray, band: tuple[float, float],
             snr: np.ndarray, tolerance: float = nz.DEFAULT_SENSITIVITY_TOLERANCE,
             whole: bool = True) -> Description:
    """What the misfit of ``channel`` in ``band`` looks like, from ``measured / model``
    weighted by ``snr = |H_model|^2 / noise`` (the ratio's precision): a local resonance
    when a base-excited SDOF explains most of it (:func:`local_resonance`); a sensor fault
    when the ratio is a constant real factor (within :data:`FLAT`): its sign flipped when
    the factor is near -1 times a positive gain, its sensitivity wrong when the factor is
    off 1 by more than 3 ``tolerance`` (the channel's calibration), and only over the
    ``whole`` channel (a sensitivity holds over every line: a factor in one band is a
    misfit); else a misfit at its largest deviation."""
    where = f"{band[0]:.1f}-{band[1]:.1f} Hz"
    weight = snr / (1.0 + snr)
    fn, zeta, share = local_resonance(f, ratio, weight) if len(f) > 8 else (np.nan, np.nan, 0.0)
    if share > 0.5 and band[0] < fn < band[1]:
        lo, hi = fn * (1 - max(zeta, 0.01)), fn * (1 + max(zeta, 0.01))
        return Description(
            f"{channel}: a resonance near {fn:.1f} Hz that the model does not have "
            f"({lo:.1f}-{hi:.1f} Hz, {100 * zeta:g} % damping; a local panel or mounting "
            f"resonance under the sensor fits it); the channel disagrees with the model in "
            f"{where}", fn, "local-resonance")
    mag = np.abs(ratio)
    k = int(np.argmax(weight * np.abs(np.log(np.maximum(mag, 1e-12)))))
    peak = float(f[k])
    g, spread = constant_factor(ratio, weight)
    if whole and spread < FLAT and abs(g.imag) < FLAT * abs(g):
        if g.real < 0:
            return Description(
                f"{channel} reads with its sign flipped (measured/model {g.real:.3g} in "
                f"{where}): a sensor fault, the sensor mounted backwards or its polarity "
                "inverted", peak, "sensor-sign", g.real)
        if abs(np.log(g.real)) > 3 * tolerance:
            return Description(
                f"{channel} reads {g.real:.3g} times the model in {where}, beyond its "
                f"{100 * tolerance:g} % calibration: a sensor fault (a sensitivity typed "
                "wrong, miswired, mislabelled or damaged sensor)", peak, "sensor-gain", g.real)
    return Description(f"{channel} disagrees with the model in {where}, most near "
                       f"{peak:.1f} Hz (measured/model {mag[k]:.2g})", peak, "misfit")


def channel_tolerances(problem: UpdateProblem) -> dict[str, float]:
    """Each channel's sensitivity tolerance (1 sigma, relative) from the problem's
    measurement-error layout (the default where none)."""
    lay = problem.nuisance
    if lay is None:
        return {n: nz.DEFAULT_SENSITIVITY_TOLERANCE for a in problem.tests
                for n in a.channel_names}
    return dict(zip(lay.channels, map(float, lay.gain_std)))


def gross_errors(problem: UpdateProblem, theta: np.ndarray, block_hz: float = BLOCK_HZ,
                 threshold: float = THRESHOLD, whole_share: float = 0.6,
                 relative: float = RELATIVE, max_channels: int = 2) -> list[Exclusion]:
    """Channels and bands whose residuals stand out (module docstring); at most the
    ``max_channels`` worst channels per call (a misfit spread over many channels is the
    model's: it stays in the fit and in the reported misfit)."""
    found = []
    tolerance = channel_tolerances(problem)
    hs = predicted(problem, theta)
    for arrays, c, h in zip(problem.tests, _chi2_lines(problem, theta, hs), hs):
        used = np.any(arrays.weight > 0, axis=2)
        block = _blocks(arrays.frequency_hz, problem.band_hz, block_hz)
        n_b = block.max() + 1
        sums = np.zeros((n_b, c.shape[1]))
        counts = np.zeros((n_b, c.shape[1]))
        np.add.at(sums, block, np.where(used, c, 0.0))
        np.add.at(counts, block, used * arrays.H.shape[2])
        means = sums / np.maximum(counts, 1) * arrays.H.shape[2]
        level = np.median(means[counts > 0])
        critical = chi2_isf_even(2 * np.maximum(counts, 1), 0.001) / (2 * np.maximum(counts, 1))
        num, den = np.zeros((n_b, c.shape[1])), np.zeros((n_b, c.shape[1]))
        np.add.at(num, block, np.where(used, np.sum(np.abs(h - arrays.H) ** 2, axis=2), 0.0))
        np.add.at(den, block, np.where(used, np.sum(np.abs(h) ** 2, axis=2), 0.0))
        rel_rms = np.sqrt(num / np.maximum(den, 1e-300))
        noise = np.zeros((n_b, c.shape[1]))
        with np.errstate(divide="ignore"):
            var = np.where(arrays.weight > 0, 2.0 / arrays.weight ** 2, 0.0)
        np.add.at(noise, block, np.where(used, np.sum(var, axis=2), 0.0))
        # a block without lines (a stepped sine's sparse lines) takes the overall level
        band_level = np.array([np.median(row[ok]) if ok.any() else level
                               for row, ok in zip(means, counts > 0)])[:, None]
        local = threshold * np.maximum(level, band_level)
        flags = ((means > local) & (means > critical * level) & (counts > 0)
                 & (rel_rms > relative) & (den > noise))
        for ch in np.flatnonzero(flags.any(axis=0)):
            runs = _runs(flags[:, ch])
            whole = sum(b - a + 1 for a, b in runs) >= whole_share * n_b
            if whole:
                runs = [(0, n_b - 1)]
            for a, b in runs:
                lines = (block >= a) & (block <= b) & used[:, ch]
                if not lines.any():
                    continue
                f = arrays.frequency_hz[lines]
                ratio = np.sum(arrays.H[lines, ch] * np.conj(h[lines, ch]), axis=1) / np.maximum(
                    np.sum(np.abs(h[lines, ch]) ** 2, axis=1), 1e-300)
                band = (float(f[0]), float(f[-1]))
                name = arrays.channel_names[ch]
                snr = np.sum(np.abs(h[lines, ch]) ** 2, axis=1) / np.maximum(
                    np.sum(var[lines, ch], axis=1), 1e-300)
                d = describe(name, f, ratio, band, snr, tolerance[name], whole)
                excess = float(np.mean(c[lines, ch]) / level)
                reason = d.reason
                if whole:     # the sensor is bad in this test: leave it out of every test
                    band, reason = (0.0, np.inf), f"{reason}; left out whole, in every test"
                found.append(Exclusion("*" if whole else arrays.name, name, band, reason,
                                       d.peak_hz, excess, d.kind, d.factor))
    ranked = list(dict.fromkeys(e.channel for e in sorted(found, key=lambda e: -e.excess)))
    return [e for e in found if e.channel in ranked[:max_channels]]


def _stale(problem: UpdateProblem, theta: np.ndarray,
           exclusions: Sequence[Exclusion], threshold: float = THRESHOLD) -> list[Exclusion]:
    """Automatic exclusions whose lines no longer stand out against the fit at ``theta``
    (mean squared noise-normalised residual below ``threshold`` times the test's median)."""
    plain = without(problem, [np.zeros(a.H.shape[:2], bool) for a in problem.tests])
    stale = []
    chi = _chi2_lines(plain, theta)
    for e in exclusions:
        if e.reason == USER:
            continue
        worst = 0.0
        for arrays, c in zip(plain.tests, chi):
            if e.test in ("*", arrays.name) and e.channel in arrays.channel_names:
                ch = arrays.channel_names.index(e.channel)
                f = arrays.frequency_hz
                lines = (f >= e.band_hz[0]) & (f <= e.band_hz[1])
                if lines.any():
                    worst = max(worst, float(np.mean(c[lines, ch]) / np.median(c)))
        if worst < threshold:
            stale.append(e)
    return stale


def _channel_view(arrays, h: np.ndarray, e: Exclusion):
    """Lines, measured/model ratio and SNR of an exclusion's channel in one test."""
    ch = arrays.channel_names.index(e.channel)
    f = arrays.frequency_hz
    lines = (f >= e.band_hz[0]) & (f <= e.band_hz[1])
    var = arrays.sigma2[lines, ch] if arrays.sigma2 is not None else np.ones(h[lines, ch].shape)
    hm = h[lines, ch]
    ratio = np.sum(arrays.H[lines, ch] * np.conj(hm), axis=1) / np.maximum(
        np.sum(np.abs(hm) ** 2, axis=1), 1e-300)
    snr = np.sum(np.abs(hm) ** 2, axis=1) / np.maximum(np.sum(2 * var, axis=1), 1e-300)
    return f[lines], ratio, snr


def redescribe(problem: UpdateProblem, theta: np.ndarray,
               exclusions: Sequence[Exclusion]) -> list[Exclusion]:
    """The automatic exclusions described again against the final fit (the first fit,
    still pulled by the gross errors, can misplace them), in the test that excites the
    channel most when the exclusion holds for every test."""
    out = []
    tolerance = channel_tolerances(problem)
    views = list(zip(problem.tests, predicted(problem, theta)))
    for e in exclusions:
        found = [_channel_view(a, h, e) for a, h in views
                 if e.reason != USER and e.test in ("*", a.name) and e.channel in a.channel_names]
        found = [v for v in found if len(v[0])]
        if not found:
            out.append(e)
            continue
        tol = tolerance[e.channel]
        f, ratio, snr = max(found, key=lambda v: float(np.sum(v[2])))
        d = describe(e.channel, f, ratio, (float(f[0]), float(f[-1])), snr, tol,
                     e.band_hz == (0.0, np.inf))
        if d.kind in SENSOR_FAULTS:
            d = _alike_in_every_test(e.channel, d, found, tol)
        reason = d.reason + ("; left out whole, in every test" if e.test == "*" else "")
        out.append(replace(e, reason=reason, peak_hz=d.peak_hz, kind=d.kind, factor=d.factor))
    return out


#: A test counts in the sensor-fault check when its SNR on the channel is at least this
#: share of the best test's.
SEEN_SHARE = 0.05


def _alike_in_every_test(channel: str, d: Description, views, tolerance: float) -> Description:
    """A sensor reads its wrong factor alike in every test that excites its channel; a
    factor that differs from test to test is the model's misfit, not the sensor's (a
    heavier rod reads low in the magnet's test only)."""
    best = max(float(np.sum(v[2])) for v in views)
    factors = [constant_factor(ratio, snr / (1.0 + snr))[0].real for _, ratio, snr in views
               if float(np.sum(snr)) >= SEEN_SHARE * best]
    if all(np.sign(g) == np.sign(d.factor) and abs(np.log(abs(g / d.factor))) <= 3 * tolerance
           for g in factors):
        return d
    listing = ", ".join(f"{g:.3g}" for g in factors)
    return Description(f"{channel} reads a different factor in each test (measured/model "
                       f"{listing}): not its sensor, which reads alike in every test, but a "
                       "misfit of the model", d.peak_hz, "misfit")


def merged(exclusions: Sequence[Exclusion]) -> list[Exclusion]:
    """One exclusion per (test, channel) band overlap: the union of overlapping bands; a
    whole channel left out of every test replaces its other exclusions."""
    whole = {e.channel for e in exclusions if e.test == "*" and e.band_hz == (0.0, np.inf)}
    keep = [e for e in exclusions if e.channel not in whole or e.test == "*"]
    out: list[Exclusion] = []
    for e in sorted(keep, key=lambda e: (e.test, e.channel, e.band_hz)):
        last = out[-1] if out else None
        if last and (last.test, last.channel) == (e.test, e.channel) and e.band_hz[0] <= last.band_hz[1]:
            big = last if last.excess >= e.excess or np.isnan(e.excess) else e
            out[-1] = replace(big, band_hz=(last.band_hz[0], max(last.band_hz[1], e.band_hz[1])))
        else:
            out.append(e)
    return out


def excluded_mask(problem: UpdateProblem, exclusions: Sequence[Exclusion]) -> list[np.ndarray]:
    """Per test: True on the (line, channel) pairs that an exclusion leaves out."""
    masks = []
    for arrays in problem.tests:
        m = np.zeros(arrays.H.shape[:2], bool)
        for e in exclusions:
            if e.test in ("*", arrays.name) and e.channel in arrays.channel_names:
                ch = arrays.channel_names.index(e.channel)
                f = arrays.frequency_hz
                m[(f >= e.band_hz[0]) & (f <= e.band_hz[1]), ch] = True
        masks.append(m)
    return masks


def nnls2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Non-negative least squares ``min |a x - b|, x >= 0`` of two columns, exactly: the
    best of the unconstrained solution (when non-negative), each column alone and zero (the
    KKT points of a two-variable problem; what :func:`scipy.optimize.nnls` returns, without
    importing scipy.optimize)."""
    candidates = [np.zeros(2)]
    for k in (0, 1):
        norm = float(a[:, k] @ a[:, k])
        if norm > 0:
            x = np.zeros(2)
            x[k] = max(float(a[:, k] @ b) / norm, 0.0)
            candidates.append(x)
    x = np.linalg.lstsq(a, b, rcond=None)[0]
    if np.all(x >= 0):
        candidates.append(x)
    return min(candidates, key=lambda x: float(np.sum((a @ x - b) ** 2)))


def _components(d2: np.ndarray, s2: np.ndarray, h2: np.ndarray) -> tuple[float, float]:
    """Weighted NNLS of ``d2 ~ kappa s2 + eps2 h2``; returns ``(kappa >= 1, eps2)``."""
    kappa, eps2 = 1.0, 0.0
    for _ in range(4):
        w = 1.0 / (kappa * s2 + eps2 * h2)
        x = nnls2(np.column_stack([s2 * w, h2 * w]), d2 * w)
        kappa, eps2 = max(x[0], 1.0), x[1]
    return float(kappa), float(eps2)


def discrepancy(problem: UpdateProblem, theta: np.ndarray,
                masks: Sequence[np.ndarray]) -> tuple[UpdateProblem, list[Discrepancy]]:
    """The problem reweighted by each channel's variance model, the excluded lines at
    weight 0, and the fitted components (module docstring)."""
    tests, found = [], []
    for arrays, h, mask in zip(problem.tests, predicted(problem, theta), masks):
        s2 = arrays.sigma2 if arrays.sigma2 is not None else 1.0 / arrays.weight ** 2
        ok = np.isfinite(s2) & ~mask[..., None]
        d2 = np.abs(h - arrays.H) ** 2 / 2
        weight = np.zeros(arrays.weight.shape)
        for ch, name in enumerate(arrays.channel_names):
            keep = ok[:, ch]
            if not keep.any():
                continue
            kappa, eps2 = _components(d2[:, ch][keep], s2[:, ch][keep],
                                      np.abs(h[:, ch][keep]) ** 2)
            var = kappa * s2[:, ch] + eps2 * np.abs(h[:, ch]) ** 2
            weight[:, ch] = np.where(keep, 1.0 / np.sqrt(np.where(keep, var, 1.0)), 0.0)
            found.append(Discrepancy(arrays.name, name, kappa, float(np.sqrt(eps2))))
        tests.append(replace(arrays, weight=weight))
    return replace(problem, tests=tuple(tests)), found


def without(problem: UpdateProblem, masks: Sequence[np.ndarray]) -> UpdateProblem:
    """The problem with the masked (line, channel) pairs at weight 0 (noise weights kept)."""
    tests = [replace(a, weight=np.where(m[..., None], 0.0, a.weight))
             for a, m in zip(problem.tests, masks)]
    return replace(problem, tests=tuple(tests))


@dataclass(frozen=True)
class Reconciled:
    """The fit after gross-error detection and reweighting.

    Attributes
    ----------
    problem : UpdateProblem
        Reweighted, exclusions at weight 0 (what the final fit minimised).
    outcome : FitOutcome
    exclusions : tuple of Exclusion
    discrepancy : tuple of Discrepancy
    noise_variance : float
        ``s^2`` of the final fit under the noise weights alone (before the discrepancy
        term): how far the model is from the data in units of the noise.
    """

    problem: UpdateProblem
    outcome: object
    exclusions: tuple[Exclusion, ...]
    discrepancy: tuple[Discrepancy, ...]
    noise_variance: float


def reconcile(problem: UpdateProblem, max_evaluations: int = 100,
              user_exclusions: Sequence[Exclusion] = (), detect: bool = True,
              rounds: int = 4) -> Reconciled:
    """Fit, leave out gross errors, reweight by the discrepancy term and refit.

    Parameters
    ----------
    problem : UpdateProblem
        Noise-weighted problem.
    user_exclusions : sequence of Exclusion
        Left out from the start, whatever the residuals.
    detect : bool
        Look for gross errors (False: only ``user_exclusions`` are left out).
    rounds : int
        Detection and reweighting rounds at most.
    """
    from hopperid.updating.fit import fit

    excl = list(user_exclusions)
    masks = excluded_mask(problem, excl)
    # a short first fit: a gross error dominates the cost and slows the descent until it
    # is left out, and the detection compares channels within a band, not with the model
    out = fit(without(problem, masks), min(max_evaluations, FIRST_EVALUATIONS), jacobian=False)
    first = out
    history = list(out.history)
    weighted = without(problem, masks)
    found: list[Discrepancy] = []
    for _ in range(rounds):
        left = MAX_CHANNELS - len({e.channel for e in excl if e.reason != USER})
        new = (gross_errors(without(problem, masks), out.theta, max_channels=min(left, 1))
               if detect and left > 0 else [])
        excl = merged(excl + new)
        masks = excluded_mask(problem, excl)
        weighted, found = discrepancy(problem, out.theta, masks)
        out = fit(weighted, max_evaluations, theta_start=out.theta, jacobian=False)
        history += [replace(it, evaluation=len(history) + k)
                    for k, it in enumerate(out.history)]
        if not new:
            break
    readmit = _stale(problem, out.theta, excl) if detect else []
    if readmit:          # exclusions the first, distorted fits made that the final one does not need
        excl = [e for e in excl if e not in readmit]
        masks = excluded_mask(problem, excl)
        weighted, found = discrepancy(problem, out.theta, masks)
        out = fit(weighted, max_evaluations, theta_start=out.theta, jacobian=False)
        history += [replace(it, evaluation=len(history) + k) for k, it in enumerate(out.history)]
    # costs of earlier rounds are under other weights: only the last round's iterates count
    last = len(history) - len(out.history)
    history = [replace(it, accepted=False) if k < last else it for k, it in enumerate(history)]
    from hopperid.updating.problem import frf_residuals

    out = replace(out, history=tuple(history), cost_initial=first.cost_initial,
                  n_evaluations=len(history), frf_jacobian=frf_residuals(weighted, out.theta)[1])
    s2 = noise_variance(without(problem, masks), out.theta)
    return Reconciled(weighted, out, tuple(redescribe(problem, out.theta, excl)), tuple(found), s2)


def noise_variance(problem: UpdateProblem, theta: np.ndarray) -> float:
    """``s^2``: the mean squared noise-normalised FRF residual over the lines with weight
    (real and imaginary parts, less the fitted terms); 1 for a perfect model."""
    from hopperid.updating.problem import frf_residuals

    r, _ = frf_residuals(problem, theta, jacobian=False)
    used = 2 * sum(int(np.count_nonzero(a.weight)) for a in problem.tests)
    return float(r @ r) / max(used - len(theta), 1)


def parse_exclusion(text: str) -> Exclusion:
    """``"s3.z:38-44"`` (a channel and band [Hz], every test) or ``"s3.z"`` (the whole
    channel) -> an :class:`Exclusion` set by the user."""
    from hopperid.errors import UpdateError

    channel, _, band = text.partition(":")
    try:
        lo, hi = (float(v) for v in band.split("-")) if band else (0.0, np.inf)
    except ValueError:
        raise UpdateError(f"exclusion {text!r}: expected CHANNEL[:LO-HI] (e.g. s3.z:38-44)") from None
    if not channel or lo > hi:
        raise UpdateError(f"exclusion {text!r}: expected CHANNEL[:LO-HI] with LO <= HI [Hz]")
    return Exclusion("*", channel, (lo, hi), USER)
