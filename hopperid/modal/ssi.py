"""Covariance-driven stochastic subspace identification (SSI-cov) of output-only records.

The output correlations ``R_k = E[y(t + k dt) y_ref(t)^T]`` at lags ``1 .. 2i - 1`` fill
the block Toeplitz matrix ``T[a, b] = R_{i + a - b}`` (``i`` block rows and columns); its
SVD gives the observability matrix ``O = U_n S_n^(1/2)`` of each order ``n`` (one SVD for
every order), ``C`` is its first block row and ``A`` solves ``O_up A = O_down`` by least
squares. The eigenvalues ``mu`` of ``A`` give the poles ``ln(mu) / dt`` [rad/s] and
``C psi`` the (unscaled) shapes. The orders make a stabilization diagram
(:func:`hopperid.modal.stabilization.build_diagram`, the shapes in the participation's
place), read by the automatic selection of FRF-based identification
(:func:`hopperid.modal.select_poles`).

The lines of a running machine (:mod:`hopperid.modal.harmonics`) are found among the
low-damping poles and kept out of the modes.

Uncertainty: the record is cut into ``blocks`` blocks whose correlation sums add up to the
whole record's; each mode is identified again, at the order of its representative pole,
with one block left out at a time, and the jackknife
``(B - 1) / B sum_b (theta_b - mean theta)^2`` is its variance (the blocks are much longer
than the correlation lags, so they are nearly independent). These are the ``fit_*_std``
fields of each :class:`~hopperid.modal.ModeEstimate`; ``frequency_std_hz`` and
``damping_ratio_std`` stay the spread over the cluster of stable poles.

References
----------
.. [1] B. Peeters, G. De Roeck, "Reference-based stochastic subspace identification for
   output-only modal analysis", Mech. Syst. Signal Process. 13 (1999) 855-878.
.. [2] E. Reynders, R. Pintelon, G. De Roeck, "Uncertainty bounds on modal parameters
   obtained from stochastic subspace identification", Mech. Syst. Signal Process. 22
   (2008) 948-969.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.modal._checks import check_orders
from hopperid.modal.era import realization_modes
from hopperid.modal.harmonics import Harmonic, LineTests, find_harmonics, is_line, remove_lines
from hopperid.modal.indicators import mac
from hopperid.modal.modes import ModeFilters
from hopperid.modal.results import (ModalResult, ModeEstimate, RejectedCandidate,
                                    StabilizationDiagram, pole_damping_ratio,
                                    pole_frequency_hz)
from hopperid.modal.selection import PoleSelection, select_poles
from hopperid.modal.settings import PoleChoice, StabilityTolerances
from hopperid.modal.stabilization import build_diagram
from hopperid.model.poles import continuous_poles, poles_in_band


@dataclass(frozen=True)
class SsiSettings:
    """Settings of SSI-cov.

    Attributes
    ----------
    orders : tuple of int
        State dimensions of the diagram (two per mode), ascending.
    block_rows : int or None
        Block rows ``i`` of the Toeplitz matrix; None: ``max(ceil(fs / (6 f_low)),
        ceil(max order / n_references) + 1)`` (``i dt`` a sixth of the period of the band's
        lowest frequency: on the virtual rig's operating logs, 300 s at 200 Hz, the
        frequency errors over six seeds were smallest for ``i`` from 12 to 25 and twice
        as large at 50).
    max_rate_factor : float
        Records sampled faster than this many times the band's upper edge are decimated
        (zero-phase FIR, an integer factor) to about that rate first: subspace poles
        crowd near ``z = 1`` when the modes are far below the sample rate.
    references : tuple of int or None
        Reference channels (indices); None: every channel.
    blocks : int
        Record blocks of the jackknife (0 or 1: none).
    cluster_tol : float
        Cut-off of the selection's cluster distance (:func:`hopperid.modal.select_poles`;
        wider than pLSCF's: a subspace pole's damping and shape wander more over orders).
    merge_tol : float
        Clusters of selected poles closer than this relative frequency [-] are one mode
        (the biggest cluster is kept).
    """

    orders: tuple[int, ...] = tuple(range(10, 101, 2))
    block_rows: int | None = None
    references: tuple[int, ...] | None = None
    blocks: int = 10
    max_rate_factor: float = 5.0
    merge_tol: float = 0.01
    cluster_tol: float = 0.05


#: Largest default block rows (a band whose lower edge is far below its upper one).
MAX_BLOCK_ROWS = 100
#: Stability tolerances of the SSI diagram: the damping of a subspace pole wanders more
#: over the orders than a pLSCF pole's (relative frequency, damping, 1 - MAC) [-].
SSI_TOLERANCES = StabilityTolerances(frequency=0.01, damping=0.1, mac=0.05)


@dataclass(frozen=True, eq=False)
class OperationalResult:
    """Output-only modes and the lines of the running machine.

    Attributes
    ----------
    modal : ModalResult
        The modes (method ``"ssi-cov"``), the diagram, the rejected candidates (lines
        among them, with the reason) and the settings.
    harmonics : tuple of Harmonic
        The lines (never reported as modes), ascending frequency.
    """

    modal: ModalResult
    harmonics: tuple[Harmonic, ...]


def block_correlations(outputs: np.ndarray, references: np.ndarray, max_lag: int,
                       blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """Sums of lagged products per record block, by FFT.

    Parameters
    ----------
    outputs : ndarray, shape (n_out, n_t)
        Responses, means removed.
    references : ndarray of int
        Reference channels.
    max_lag : int
        Largest lag [samples].
    blocks : int
        Number of contiguous blocks (>= 1).

    Returns
    -------
    sums : ndarray, shape (blocks, max_lag + 1, n_out, n_ref)
        ``sum_t y[:, t + k] y[ref, t]`` within each block.
    counts : ndarray, shape (blocks, max_lag + 1)
        Number of products in each sum.
    """
    n_t = outputs.shape[1]
    edges = np.linspace(0, n_t, blocks + 1).astype(int)
    sums, counts = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        y = outputs[:, a:b]
        n = y.shape[1]
        if n <= 2 * max_lag:
            raise IdentificationError(
                f"ssi_cov: a record block of {n} samples ({blocks} blocks) is too short for "
                f"lags up to {max_lag} samples (2 x the block rows); raise the band's lower "
                "edge, or use fewer blocks or block rows")
        nfft = 1 << int(np.ceil(np.log2(n + max_lag + 1)))
        Y = np.fft.rfft(y, nfft, axis=1)
        cross = np.fft.irfft(Y[:, None, :] * np.conj(Y[None, references, :]), nfft, axis=2)
        sums.append(np.moveaxis(cross[:, :, :max_lag + 1], 2, 0))
        counts.append(n - np.arange(max_lag + 1))
    return np.array(sums), np.array(counts, dtype=float)


def toeplitz(R: np.ndarray, block_rows: int) -> np.ndarray:
    """Block Toeplitz matrix ``T[a, b] = R[i + a - b]`` of correlations ``R[lag, out, ref]``."""
    i = block_rows
    n_out, n_ref = R.shape[1:]
    T = np.empty((i * n_out, i * n_ref))
    for a in range(i):
        for b in range(i):
            T[a * n_out:(a + 1) * n_out, b * n_ref:(b + 1) * n_ref] = R[i + a - b]
    return T


#: Largest condition number of the shifted observability matrix's triangle for which the
#: orders share one QR factorization (:func:`_shift_operators`); beyond it each order's
#: least squares is solved on its own.
SHARED_QR_CONDITION = 1e8


def _shift_operators(U: np.ndarray, S: np.ndarray, orders: Sequence[int], n_out: int
                     ) -> dict[int, np.ndarray]:
    """The state matrix ``A_n = O_n[:-n_out]^+ O_n[n_out:]`` of every order, ``O_n = U_n
    S_n^(1/2)``.

    One QR factorization ``U[:-n_out] = Q R`` of the largest order serves them all: the
    first ``n`` columns are ``Q_n R_n``, so ``A_n = S_n^(-1/2) R_n^-1 (Q^T U[n_out:])_n
    S_n^(1/2)`` (a triangular solve per order instead of a least squares on the tall
    matrix). When ``R`` is ill-conditioned (:data:`SHARED_QR_CONDITION`) every order is
    solved by its own least squares.
    """
    top = max(orders)
    upper, lower = U[:-n_out, :top], U[n_out:, :top]
    Q, R = np.linalg.qr(upper)
    if not np.linalg.cond(R) <= SHARED_QR_CONDITION:     # (a leading block's is no larger)
        root = np.sqrt(S)
        return {n: np.linalg.lstsq(upper[:, :n] * root[:n], lower[:, :n] * root[:n],
                                   rcond=None)[0] for n in orders}
    G = Q.T @ lower
    out = {}
    for n in orders:
        root = np.sqrt(S[:n])
        a = np.linalg.solve(R[:n, :n], G[:n, :n])
        out[n] = a * root[None, :] / root[:, None]
    return out


def _realize(U: np.ndarray, A: np.ndarray, S: np.ndarray, n_out: int, dt_s: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Poles [rad/s] and shapes ``C psi`` of the order of ``A`` (from :func:`_shift_operators`)."""
    n = len(A)
    mu, psi = np.linalg.eig(A)
    return continuous_poles(mu, dt_s), (U[:n_out, :n] * np.sqrt(S[:n])) @ psi


def ssi_cov_poles(T: np.ndarray, n_out: int, dt_s: float, orders: Sequence[int],
                  band_hz: tuple[float, float]) -> list[tuple]:
    """Per order ``(order, poles, shapes[n_out, n])`` in the band, ascending frequency."""
    U, S, _ = np.linalg.svd(T, full_matrices=False)
    if max(orders) > S.size:
        raise IdentificationError(f"ssi_cov: order {max(orders)} exceeds the Toeplitz "
                                  f"matrix's rank bound {S.size}; use more block rows")
    operators = _shift_operators(U, S, orders, n_out)
    out = []
    for n in orders:
        poles, shapes = _realize(U, operators[n], S, n_out, dt_s)
        idx = poles_in_band(poles, band_hz)
        out.append((n, poles[idx], shapes[:, idx]))
    return out


def _check(outputs: np.ndarray, rate_hz: float, band_hz: tuple[float, float]) -> np.ndarray:
    y = np.asarray(outputs, dtype=float)
    if y.ndim != 2 or y.shape[0] < 1:
        raise IdentificationError(f"ssi_cov: outputs must be outputs[channel, sample], got "
                                  f"shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise IdentificationError("ssi_cov: outputs hold non-finite samples")
    if not (rate_hz > 0 and 0 < band_hz[0] < band_hz[1] <= rate_hz / 2):
        raise IdentificationError(f"ssi_cov: band_hz={band_hz} must lie in 0-{rate_hz / 2:g} "
                                  f"Hz (sample_rate_hz={rate_hz:g})")
    return y - y.mean(axis=1, keepdims=True)


def _scaled(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Channels scaled to unit RMS (so that no loud channel dominates the SVD) and the
    scale [channel unit] that takes the shapes back."""
    rms = np.sqrt(np.mean(y ** 2, axis=1))
    if np.any(rms == 0):
        raise IdentificationError(f"ssi_cov: channel(s) {np.flatnonzero(rms == 0).tolist()} "
                                  "are constant")
    return y / rms[:, None], rms


def _block_rows(s: SsiSettings, rate_hz: float, band_hz: tuple[float, float], n_ref: int) -> int:
    if s.block_rows is not None:
        return int(s.block_rows)
    rows = min(int(np.ceil(rate_hz / (6 * band_hz[0]))), MAX_BLOCK_ROWS)
    return max(rows, int(np.ceil(max(s.orders) / n_ref)) + 1)


def _decimated(y: np.ndarray, rate_hz: float, band_hz: tuple[float, float], factor: float
               ) -> tuple[np.ndarray, float]:
    """``y`` decimated by the integer ``q = floor(rate / (factor f_high))`` (>= 2), zero
    phase, and its new rate [Hz]; unchanged when ``q < 2``."""
    q = int(rate_hz // (factor * band_hz[1]))
    if q < 2:
        return y, rate_hz
    from scipy.signal import decimate

    return decimate(y, q, ftype="fir", axis=1, zero_phase=True), rate_hz / q


def identify_ssi_cov(outputs: np.ndarray, sample_rate_hz: float, *, band_hz: tuple[float, float],
                     settings: SsiSettings = SsiSettings(), operating_hz: Sequence[float] = (),
                     lines: LineTests = LineTests(), choice: PoleChoice = PoleChoice(),
                     filters: ModeFilters = ModeFilters(),
                     tolerances: StabilityTolerances = SSI_TOLERANCES) -> OperationalResult:
    """Identify modes from responses alone with SSI-cov, the lines told apart.

    Two passes: the first diagram finds the lines (:func:`~hopperid.modal.harmonics.
    find_harmonics`); their sinusoids are subtracted (:func:`~hopperid.modal.harmonics.
    remove_lines`) and the modes come from the second diagram, of the cleaned record.
    Each pass scales the channels to unit RMS (the shapes are scaled back).

    Parameters
    ----------
    outputs : ndarray, shape (n_out, n_t)
        Response channels (e.g. accelerations [m/s^2]), uniformly sampled.
    sample_rate_hz : float
        Sample rate [Hz].
    band_hz : (float, float)
        Band [Hz]: poles outside it are dropped.
    settings : SsiSettings
        Orders, block rows, references and jackknife blocks.
    operating_hz : sequence of float
        Known operating frequencies [Hz] whose multiples are lines.
    lines : LineTests
        Thresholds of the harmonic tests (:mod:`hopperid.modal.harmonics`).
    choice, filters, tolerances
        As in :func:`hopperid.modal.identify_plscf` (no detectability filter); the
        default tolerances are :data:`SSI_TOLERANCES`.

    Returns
    -------
    OperationalResult
        Modes with unscaled shapes at the outputs (no participation: no input is known),
        and the harmonics.
    """
    band_hz = (float(band_hz[0]), float(band_hz[1]))
    y, sample_rate_hz = _decimated(_check(outputs, sample_rate_hz, band_hz), sample_rate_hz,
                                   band_hz, settings.max_rate_factor)
    orders = check_orders("identify_ssi_cov", settings.orders)
    refs = np.arange(y.shape[0]) if settings.references is None else \
        np.asarray(settings.references, dtype=int)
    rows = _block_rows(settings, sample_rate_hz, band_hz, refs.size)
    args = (refs, rows, 1.0 / sample_rate_hz, orders, band_hz, tolerances)
    first = _pass(y, max(settings.blocks, 1), *args)
    harmonics = find_harmonics(first.diagram, y, sample_rate_hz, operating_hz=operating_hz,
                               tests=lines)
    if harmonics:
        y, refined = remove_lines(y, sample_rate_hz, [h.frequency_hz for h in harmonics])
        harmonics = tuple(dataclasses.replace(h, frequency_hz=float(f))
                          for h, f in zip(harmonics, refined))
        first = _pass(y, max(settings.blocks, 1), *args)
    sel = select_poles(first.diagram, near_hz=choice.near_hz, min_stable=choice.min_stable,
                       damping_range=filters.damping_range, cluster_tol=settings.cluster_tol)
    sel, line_rejects = _without_lines(sel, harmonics, lines)
    sel, duplicates = _without_duplicates(sel, settings.merge_tol)
    modes, rejected = realization_modes(
        sel, [(n, p, np.zeros((0, p.size), complex), s) for n, p, s in first.per_order],
        filters, "ssi-cov")
    unstable: list[RejectedCandidate] = []
    if settings.blocks > 1 and modes:
        modes, unstable = _jackknife(modes, sel, first, *args)
    info = {"method": "ssi-cov", "band_hz": band_hz, "orders": orders, "block_rows": rows,
            "sample_rate_hz": sample_rate_hz,
            "references": refs.tolist(), "blocks": settings.blocks,
            "operating_hz": list(operating_hz), "line_tests": dataclasses.asdict(lines),
            "lines_removed_hz": [h.frequency_hz for h in harmonics],
            "min_stable": choice.min_stable, "near_hz": choice.near_hz}
    rejects = (*sel.rejected, *line_rejects, *duplicates, *rejected, *unstable)
    return OperationalResult(ModalResult(tuple(modes), first.diagram, rejects, info), harmonics)


@dataclass(frozen=True, eq=False)
class _Pass:
    """One SSI-cov pass: the diagram, its poles and shapes per order, the block sums."""

    diagram: StabilizationDiagram
    per_order: list[tuple]
    sums: np.ndarray
    counts: np.ndarray
    rms: np.ndarray


def _pass(y: np.ndarray, blocks: int, refs: np.ndarray, rows: int, dt: float,
          orders: Sequence[int], band_hz: tuple[float, float],
          tolerances: StabilityTolerances) -> _Pass:
    scaled, rms = _scaled(y)
    sums, counts = block_correlations(scaled, refs, 2 * rows, blocks)
    R = sums.sum(axis=0) / counts.sum(axis=0)[:, None, None]
    per_order = [(n, p, rms[:, None] * shapes) for n, p, shapes in
                 ssi_cov_poles(toeplitz(R, rows), y.shape[0], dt, orders, band_hz)]
    diagram = build_diagram(per_order, band_hz, tolerances=tolerances, method="ssi-cov")
    return _Pass(diagram, per_order, sums, counts, rms)


def _subset(sel: PoleSelection, keep: np.ndarray) -> PoleSelection:
    return dataclasses.replace(
        sel, poles_rad_s=sel.poles_rad_s[keep], frequency_hz=sel.frequency_hz[keep],
        frequency_std_hz=sel.frequency_std_hz[keep], damping_ratio=sel.damping_ratio[keep],
        damping_ratio_std=sel.damping_ratio_std[keep], participation=sel.participation[:, keep],
        n_stable=sel.n_stable[keep])


def _without_duplicates(sel: PoleSelection, tol: float
                        ) -> tuple[PoleSelection, list[RejectedCandidate]]:
    """The selection without the clusters that are a bigger one's mode split by the
    clustering (a heavily damped mode's poles wander over the orders more than the cut-off):
    closer in frequency than ``max(tol, zeta)`` (relative: within the half-power band) with
    a shape MAC above 0.8."""
    keep = np.ones(sel.frequency_hz.size, dtype=bool)
    rejected = []
    f, z, shapes = sel.frequency_hz, sel.damping_ratio, sel.participation
    same = mac(shapes, shapes) > 0.8 if f.size else np.zeros((0, 0), bool)
    for k in np.argsort(-sel.n_stable, kind="stable"):
        bigger = [j for j in np.flatnonzero(keep) if j != k and sel.n_stable[j] >= sel.n_stable[k]
                  and abs(f[j] / f[k] - 1) < max(tol, min(z[j], z[k])) and same[j, k]]
        if bigger:
            keep[k] = False
            rejected.append(RejectedCandidate(
                float(sel.frequency_hz[k]), float(sel.damping_ratio[k]), int(sel.n_stable[k]),
                f"duplicate of the cluster at {sel.frequency_hz[bigger[0]]:.4f} Hz "
                f"({sel.n_stable[bigger[0]]} stable poles)"))
    return _subset(sel, keep), rejected


def _without_lines(sel: PoleSelection, harmonics: Sequence[Harmonic], lines: LineTests
                   ) -> tuple[PoleSelection, list[RejectedCandidate]]:
    """The selection without the clusters that are lines, and those as rejected."""
    hits = [is_line(float(f), float(z), harmonics, lines)
            for f, z in zip(sel.frequency_hz, sel.damping_ratio)]
    keep = np.array([h is None for h in hits], dtype=bool)
    rejected = [RejectedCandidate(float(sel.frequency_hz[k]), float(sel.damping_ratio[k]),
                                  int(sel.n_stable[k]),
                                  f"a harmonic line at {h.frequency_hz:.4f} Hz, not a mode "
                                  f"({h.evidence})") for k, h in enumerate(hits) if h is not None]
    return _subset(sel, keep), rejected


def _order_of(pole: complex, per_order: Sequence[tuple]) -> int:
    for n, poles, _ in per_order:
        if np.any(poles == pole):
            return int(n)
    raise IdentificationError("ssi_cov: a selected pole is in no order of the diagram")


def _nearest(f: np.ndarray, z: np.ndarray, shapes: np.ndarray, mode: ModeEstimate) -> int | None:
    """Index of the pole closest to ``mode`` in frequency, damping and shape (None: none near)."""
    if f.size == 0:
        return None
    d = (np.abs(f - mode.frequency_hz) / mode.frequency_hz + np.abs(z - mode.damping_ratio)
         + 1 - mac(shapes, mode.shape[:, None])[:, 0])
    k = int(np.argmin(d))
    return k if d[k] < 0.1 else None


def _jackknife(modes: list[ModeEstimate], sel: PoleSelection, full: _Pass, refs: np.ndarray,
               rows: int, dt: float, orders: Sequence[int], band_hz: tuple[float, float],
               tolerances: StabilityTolerances
               ) -> tuple[list[ModeEstimate], list[RejectedCandidate]]:
    """Modes with the leave-one-block-out jackknife std in their ``fit_*_std`` fields, and
    those that some leave-one-out identifications (more than one) do not find again."""
    order = {}
    for j, m in enumerate(modes):
        k = int(np.argmin(np.abs(sel.poles_rad_s - m.pole_rad_s)))
        order[j] = _order_of(complex(sel.poles_rad_s[k]), full.per_order)
    wanted = sorted(set(order.values()))
    sums, counts = full.sums, full.counts
    B, n_out = sums.shape[0], sums.shape[2]
    est = np.full((B, len(modes), 2), np.nan)
    total, n_total = sums.sum(axis=0), counts.sum(axis=0)
    for b in range(B):
        R = (total - sums[b]) / (n_total - counts[b])[:, None, None]
        found = {n: (p, s) for n, p, s in ssi_cov_poles(toeplitz(R, rows), n_out, dt, wanted,
                                                         band_hz)}
        for j, m in enumerate(modes):
            poles, shapes = found[order[j]]
            k = _nearest(pole_frequency_hz(poles), pole_damping_ratio(poles),
                         full.rms[:, None] * shapes, m)
            if k is not None:
                est[b, j] = pole_frequency_hz(poles[k]), pole_damping_ratio(poles[k])
    kept, rejected = [], []
    for j, m in enumerate(modes):
        found = int(np.all(np.isfinite(est[:, j]), axis=1).sum())
        if found < B - 1:
            rejected.append(RejectedCandidate(
                m.frequency_hz, m.damping_ratio, m.n_stable,
                f"found again in only {found} of the {B} identifications that each leave one "
                f"{B}th of the record out (not a property of the whole record)"))
        else:
            kept.append(_with_std(m, est[:, j]))
    return kept, rejected


def _with_std(mode: ModeEstimate, est: np.ndarray) -> ModeEstimate:
    """``mode`` with the jackknife std of its leave-one-out estimates ``est[block, (f, zeta)]``
    (those that found it)."""
    ok = np.all(np.isfinite(est), axis=1)
    e = est[ok]
    var = (ok.sum() - 1) / ok.sum() * np.sum((e - e.mean(axis=0)) ** 2, axis=0)
    return dataclasses.replace(mode, fit_frequency_std_hz=float(np.sqrt(var[0])),
                               fit_damping_ratio_std=float(np.sqrt(var[1])))
