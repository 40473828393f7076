"""Modes of measured FRFs read from universal files, of any structure.

pLSCF, automatic pole selection, output-error refinement and LSFD (the functions of
:mod:`hopperid.modal`) on an :class:`~hopperid.exchange.functions.FrfSet`. Shapes are at
the measured DOFs:

- roving accelerometer (many responses, few references): shapes at the responses;
- roving hammer (one or few responses, many references): by reciprocity
  ``H[i, j] = H[j, i]`` the references play the responses, and the shapes are at them.

Mobility and receptance are turned into accelerance first (same poles and shapes). A file
carries no FRF variance, so the identification runs twice: unweighted first, then
weighted by the first fit's residual (its running median per FRF: the noise level at
each line), which the second keeps unless it fares worse. Poles
whose peak is not inside the band (they absorb what lies beyond it) are left out before
the refinement; the model order comes from the number of resonance peaks, and is raised
when a refinement diverges or a close pair comes out as one mode of low MPC.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.findings import REFINEMENT_DIVERGED, findings_of
from hopperid.exchange.functions import FrfSet
from hopperid.exchange.read import Dof
from hopperid.frf._checks import band_mask
from hopperid.frf.filters import running_median
from hopperid.modal.identify import modes_from_diagram
from hopperid.modal.lsfd import lsfd
from hopperid.modal.modes import ModeFilters
from hopperid.modal.peak import suggested_max_order
from hopperid.modal.plscf import plscf_diagram
from hopperid.modal.results import ModalResult, RejectedCandidate
from hopperid.modal.selection import select_poles
from hopperid.modal.settings import Bootstrap, PoleChoice
from hopperid.model.response import FRF_POWER, convert_frf


@dataclass(frozen=True, eq=False)
class FrfModes:
    """Modes identified from a set of measured FRFs.

    Attributes
    ----------
    modal : ModalResult
        Shapes ``modes[k].shape`` at :attr:`shape_dofs`; ``settings`` adds
        ``orders_tried``, ``weighted`` (the noise-model pass was kept), ``reciprocal``.
    shape_dofs : tuple of Dof
        The DOF of each shape entry.
    reciprocal : bool
        The references were taken as responses (roving hammer).
    band_hz : (float, float)
    frf : FrfSet
    """

    modal: ModalResult
    shape_dofs: tuple[Dof, ...]
    reciprocal: bool
    band_hz: tuple[float, float]
    frf: FrfSet


def default_band(frequency_hz: np.ndarray) -> tuple[float, float]:
    """The whole measured band without its 0 Hz line [Hz]."""
    f = np.asarray(frequency_hz)
    positive = f[f > 0]
    if positive.size < 4:
        raise IdentificationError("fewer than 4 positive frequency lines to identify on")
    return float(positive[0]), float(positive[-1])


def identify_frf_set(frfs: FrfSet, *, band_hz: tuple[float, float] | None = None,
                     orders: Sequence[int] | None = None) -> FrfModes:
    """Identify the modes of measured FRFs (no model, no setup needed).

    Parameters
    ----------
    frfs : FrfSet
    band_hz : (float, float), optional
        Band [Hz]; default the whole measured band above 0 Hz.
    orders : sequence of int, optional
        pLSCF model orders; default ``range(2, n + 1)`` with ``n`` from
        :func:`suggested_max_order` (raised to ``4n/3``, ``5n/3`` when needed).

    Returns
    -------
    FrfModes
    """
    f = frfs.estimate.frequency_hz
    band = tuple(band_hz) if band_hz is not None else default_band(f)
    mask = band_mask(f, band, where="identify_frf_set", name="band_hz", error=IdentificationError)
    if np.count_nonzero(mask) < 4:
        raise IdentificationError(f"band {band[0]:g}..{band[1]:g} Hz holds fewer than 4 of the "
                                  f"files' {f.size} lines ({f[0]:g}..{f[-1]:g} Hz)")
    # accelerance spreads the modes' levels least over a wide band (same poles and shapes);
    # an FRF of another kind ("other") is identified as it is
    H = frfs.estimate.H if frfs.frf_type not in FRF_POWER else \
        convert_frf(frfs.estimate.H, f, frfs.frf_type, "accelerance")
    reciprocal = H.shape[1] > H.shape[0]
    H = H.transpose(1, 0, 2) if reciprocal else H
    fb, Hb = f[mask], H[:, :, mask]
    order_lists = [list(orders)] if orders is not None else \
        [list(range(2, n + 1)) for n in candidate_orders(Hb)]
    first = best_attempt(fb, Hb, band, order_lists, None)
    variance = noise_model(fb, Hb, first[1], band)
    second = best_attempt(fb, Hb, band, order_lists, variance) if variance is not None else None
    key, modal, caught = first if second is None or second[0] < first[0] else second
    for w in caught:
        warnings.warn(w.message, stacklevel=2)
    settings = {**modal.settings, "weighted": modal is not first[1], "reciprocal": reciprocal}
    return FrfModes(dataclasses.replace(modal, settings=settings),
                    tuple(frfs.references if reciprocal else frfs.responses), reciprocal,
                    (float(band[0]), float(band[1])), frfs)


def candidate_orders(H: np.ndarray, highest: int = 120) -> list[int]:
    """Highest orders to try, in turn: ``n`` (:func:`suggested_max_order`), ``4n/3``,
    ``5n/3`` (at most ``highest``)."""
    n = suggested_max_order(H, highest=highest)
    return list(dict.fromkeys(min(n * k // 3, highest) for k in (3, 4, 5)))


def clean_count(modal: ModalResult, min_mpc: float = 0.9) -> int:
    """Modes with a collinear shape (MPC >= ``min_mpc``) minus those without: two modes
    fitted by one pole give a shape of low MPC."""
    good = sum(m.mpc >= min_mpc for m in modal.modes)
    return good - (len(modal.modes) - good)


def best_attempt(f: np.ndarray, H: np.ndarray, band: tuple[float, float],
                 order_lists: Sequence[Sequence[int]], variance: np.ndarray | None):
    """Identify with each list of orders in turn until one neither diverges nor gives a
    mode of low MPC; return the best ``(key, modal, warnings)``: no divergence first,
    then the most collinear modes, then the first tried. A list of orders too high for the
    band (:class:`IdentificationError`) is passed over; the first such error is raised
    when every list is."""
    tried, failed = [], []
    for k, orders in enumerate(order_lists):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                modal = _identify(f, H, band, orders, variance)
            except IdentificationError as exc:   # orders too high for the band: try the next
                failed.append(exc)
                continue
        diverged = bool(findings_of(caught, REFINEMENT_DIVERGED))
        tried.append(((not diverged, clean_count(modal), -k), modal, list(caught)))
        if not diverged and clean_count(modal) == len(modal.modes):
            break
    if not tried:
        raise failed[0]
    key, modal, caught = max(tried, key=lambda t: t[0])
    settings = {**modal.settings, "orders_tried": [max(o) for o in order_lists[:len(tried) + len(failed)]]}
    return key[:2], dataclasses.replace(modal, settings=settings), caught


def noise_model(f: np.ndarray, H: np.ndarray, modal: ModalResult,
                band: tuple[float, float], lines: int = 31) -> np.ndarray | None:
    """Per-line variance ``E|dH|^2`` of each FRF from the residual of an LSFD fit with
    ``modal``'s poles: its running median over ``lines`` lines, divided by ln 2 (the
    median of an exponential variable is ln 2 times its mean).

    Returns None when there is no mode to fit with.
    """
    if not modal.modes:
        return None
    fit = lsfd(f, H, np.array([m.pole_rad_s for m in modal.modes]), band_hz=band)
    resid = np.abs(H - fit.reconstructed) ** 2
    var = running_median(resid, min(lines, f.size)) / np.log(2)
    floor = 1e-12 * np.max(var, axis=2, keepdims=True)
    var = np.maximum(var, np.maximum(floor, np.finfo(float).tiny))
    return var if np.all(np.isfinite(var)) else None


def inside_band(frequency_hz: float, damping_ratio: float, band_hz: tuple[float, float],
                widths: float = 1.5) -> bool:
    """Whether a pole's peak, ``widths`` half-power bandwidths ``2 zeta f`` either side,
    lies inside the band (a pole at the edge mostly absorbs what lies beyond it)."""
    half = widths * 2 * damping_ratio * frequency_hz
    return band_hz[0] <= frequency_hz - half and frequency_hz + half <= band_hz[1]


def _identify(f: np.ndarray, H: np.ndarray, band: tuple[float, float],
              orders: Sequence[int], variance: np.ndarray | None) -> ModalResult:
    """pLSCF diagram, automatic selection without the band-edge poles, refinement, LSFD."""
    diagram = plscf_diagram(f, H, band_hz=band, orders=orders, variance=variance)
    sel = select_poles(diagram)
    inner = [float(fk) for fk, zk in zip(sel.frequency_hz, sel.damping_ratio)
             if inside_band(fk, zk, band)]
    edge = tuple(RejectedCandidate(float(fk), float(zk), int(n),
                                   "at the band edge (its peak is not inside the band)")
                 for fk, zk, n in zip(sel.frequency_hz, sel.damping_ratio, sel.n_stable)
                 if not inside_band(fk, zk, band))
    settings = {"method": "plscf", "band_hz": tuple(band), "orders": list(orders),
                "refine": True, "filters": dataclasses.asdict(ModeFilters()),
                "noise_model": variance is not None}
    if not inner:
        return ModalResult((), diagram, tuple(sel.rejected) + edge, {**settings, "refined": False})
    found = modes_from_diagram(f, H, diagram, variance=variance, refine=True,
                               choice=PoleChoice(near_hz=tuple(inner)), filters=ModeFilters(),
                               bootstrap=Bootstrap(), settings=settings)
    # the selection's own rejections (small clusters) were made before near_hz was applied;
    # modes the refinement or the weak-mode search moved to the edge are left out too
    kept = tuple(sorted((m for m in found.modes
                         if inside_band(m.frequency_hz, m.damping_ratio, band)),
                        key=lambda m: m.frequency_hz))
    moved = tuple(RejectedCandidate(m.frequency_hz, m.damping_ratio, m.n_stable,
                                    "at the band edge after the fit") for m in found.modes
                  if m not in kept)
    return dataclasses.replace(found, modes=kept, rejected=tuple(sel.rejected) + edge
                               + tuple(found.rejected) + moved)
