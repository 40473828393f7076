"""Modes of measured FRFs read from universal files, of any structure.

pLSCF with automatic pole selection, refinement and LSFD (:func:`hopperid.modal.identify_plscf`)
on an :class:`~hopperid.exchange.functions.FrfSet`. Shapes are at the measured DOFs:

- roving accelerometer (many responses, few references): shapes at the responses;
- roving hammer (one or few responses, many references): by reciprocity
  ``H[i, j] = H[j, i]`` the references play the responses, and the shapes are at them.

The files carry no FRF variance, so the fits are unweighted (optionally with each response
row scaled to unit RMS over the band).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.exchange.functions import FrfSet
from hopperid.exchange.read import Dof
from hopperid.modal.identify import modes_from_diagram
from hopperid.modal.modes import ModeFilters
from hopperid.modal.plscf import plscf_diagram
from hopperid.modal.results import ModalResult, ModeEstimate, RejectedCandidate
from hopperid.modal.selection import select_poles


@dataclass(frozen=True, eq=False)
class FrfModes:
    """Modes identified from a set of measured FRFs.

    Attributes
    ----------
    modal : ModalResult
        Shapes ``modes[k].shape`` at :attr:`shape_dofs` (rescaled back from the per-row
        normalisation, so that they are in the FRFs' own scale).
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


def suggested_max_order(H: np.ndarray, prominence_decades: float = 0.3,
                        depth_decades: float = 3.0, lowest: int = 60, highest: int = 120
                        ) -> int:
    """Highest pLSCF order for the band: 10 per resonance peak of the summed power.

    Peaks of ``log10 sum |H|^2`` (over rows and columns) that stand out by
    ``prominence_decades`` and lie within ``depth_decades`` of the highest (not in the
    noise floor) are counted; each needs two poles per reference and the noise modes as
    many again, with margin for close pairs hidden in one peak.
    """
    from scipy.signal import find_peaks

    power = np.log10(np.sum(np.abs(H) ** 2, axis=(0, 1)) + np.finfo(float).tiny)
    peaks, _ = find_peaks(power, prominence=prominence_decades,
                          height=power.max() - depth_decades)
    return int(np.clip(12 * peaks.size // max(H.shape[1], 1), lowest, highest))


def row_scale(H: np.ndarray) -> np.ndarray:
    """RMS of each row of ``H[row, column, f]`` (over columns and lines); 1 where zero.

    Dividing rows by it keeps the residues rank one (``phi_o / s_o * L_i``)."""
    scale = np.sqrt(np.mean(np.abs(H) ** 2, axis=(1, 2)))
    return np.where(scale > 0, scale, 1.0)


def identify_frf_set(frfs: FrfSet, *, band_hz: tuple[float, float] | None = None,
                     orders: Sequence[int] | None = None, normalise_rows: bool = False
                     ) -> FrfModes:
    """Identify the modes of measured FRFs (no model, no setup needed).

    Parameters
    ----------
    frfs : FrfSet
    band_hz : (float, float), optional
        Band [Hz]; default the whole measured band above 0 Hz.
    orders : sequence of int, optional
        pLSCF model orders; default ``range(2, n + 1)`` with ``n`` from
        :func:`suggested_max_order`, and once more with ``1.5 n`` when a mode's shape is
        not collinear (see :func:`clean_count`).
    normalise_rows : bool
        Divide each response row by its RMS before fitting (equal weight per channel).

    Returns
    -------
    FrfModes
    """
    est = frfs.estimate
    f = est.frequency_hz
    band = tuple(band_hz) if band_hz is not None else default_band(f)
    mask = (f >= band[0]) & (f <= band[1])
    if np.count_nonzero(mask) < 4:
        raise IdentificationError(f"band {band[0]:g}..{band[1]:g} Hz holds fewer than 4 of the "
                                  f"files' {f.size} lines ({f[0]:g}..{f[-1]:g} Hz)")
    H = est.H
    reciprocal = H.shape[1] > H.shape[0]
    if reciprocal:
        H = H.transpose(1, 0, 2)
    dofs = frfs.references if reciprocal else frfs.responses
    scale = row_scale(H[:, :, mask]) if normalise_rows else np.ones(H.shape[0])
    Hb = H[:, :, mask] / scale[:, None, None]
    modal = _identify(f[mask], Hb, band, orders) if orders is not None else \
        _identify_auto_order(f[mask], Hb, band)
    modes = tuple(_rescaled(m, scale) for m in modal.modes)
    return FrfModes(ModalResult(modes, modal.diagram, modal.rejected,
                                {**modal.settings, "row_normalised": normalise_rows,
                                 "reciprocal": reciprocal}),
                    tuple(dofs), reciprocal, (float(band[0]), float(band[1])), frfs)


def clean_count(modal: ModalResult, min_mpc: float = 0.9) -> int:
    """Modes with a collinear shape (MPC >= ``min_mpc``) minus those without: two modes
    fitted by one pole give a shape of low MPC."""
    good = sum(m.mpc >= min_mpc for m in modal.modes)
    return good - (len(modal.modes) - good)


def _attempt(f: np.ndarray, H: np.ndarray, band: tuple[float, float], n: int
             ) -> tuple[ModalResult, list[warnings.WarningMessage]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        modal = _identify(f, H, band, range(2, n + 1))
    return modal, list(caught)


def _identify_auto_order(f: np.ndarray, H: np.ndarray, band: tuple[float, float],
                         highest: int = 120) -> ModalResult:
    """Identify at the suggested order ``n``; when a refinement diverged or a mode's shape
    is not collinear (a close pair fitted as one), again at ``4n/3`` and ``5n/3`` (at most
    ``highest``), keeping the best: no divergence first, then the most collinear modes,
    then the lowest order. The kept attempt's warnings are re-issued."""
    n = suggested_max_order(H, highest=highest)
    tried = []
    for order in dict.fromkeys(min(n * k // 3, highest) for k in (3, 4, 5)):
        modal, caught = _attempt(f, H, band, order)
        diverged = any("diverged" in str(w.message) for w in caught)
        tried.append(((not diverged, clean_count(modal), -order), modal, caught))
        if not diverged and clean_count(modal) == len(modal.modes):
            break
    _, modal, caught = max(tried, key=lambda t: t[0])
    for w in caught:
        warnings.warn(str(w.message), w.category, stacklevel=3)
    return dataclasses.replace(modal, settings={**modal.settings,
                                                "orders_tried": [-t[0][2] for t in tried]})


def inside_band(frequency_hz: float, damping_ratio: float, band_hz: tuple[float, float],
                widths: float = 3.0) -> bool:
    """Whether a pole's peak, ``widths`` half-power bandwidths ``2 zeta f`` either side,
    lies inside the band (a pole at the edge mostly absorbs what lies beyond it)."""
    half = widths * 2 * damping_ratio * frequency_hz
    return band_hz[0] <= frequency_hz - half and frequency_hz + half <= band_hz[1]


def _identify(f: np.ndarray, H: np.ndarray, band: tuple[float, float],
              orders: Sequence[int]) -> ModalResult:
    """pLSCF diagram, automatic selection without the band-edge poles, refinement, LSFD."""
    diagram = plscf_diagram(f, H, band_hz=band, orders=orders)
    sel = select_poles(diagram)
    inner = [float(fk) for fk, zk in zip(sel.frequency_hz, sel.damping_ratio)
             if inside_band(fk, zk, band)]
    edge = tuple(RejectedCandidate(float(fk), float(zk), int(n),
                                   "at the band edge (its peak is not inside the band)")
                 for fk, zk, n in zip(sel.frequency_hz, sel.damping_ratio, sel.n_stable)
                 if not inside_band(fk, zk, band))
    settings = {"method": "plscf", "band_hz": tuple(band), "orders": list(orders),
                "refine": True, "near_hz": None, "min_stable": None,
                "filters": dataclasses.asdict(ModeFilters()), "n_bootstrap": 0, "seed": 0,
                "weighted": False}
    if not inner:
        return ModalResult((), diagram, tuple(sel.rejected) + edge, {**settings, "refined": False})
    found = modes_from_diagram(f, H, diagram, variance=None, refine=True, near_hz=inner,
                               min_stable=None, filters=ModeFilters(), n_bootstrap=0, seed=0,
                               settings=settings)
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


def _rescaled(mode: ModeEstimate, scale: np.ndarray) -> ModeEstimate:
    shape = mode.shape * scale
    k = int(np.argmax(np.abs(shape)))
    shape = shape / np.linalg.norm(shape) * np.exp(-1j * np.angle(shape[k]))
    return dataclasses.replace(mode, shape=shape)
