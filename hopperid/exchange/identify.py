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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.exchange.functions import FrfSet
from hopperid.exchange.read import Dof
from hopperid.modal.identify import identify_plscf
from hopperid.modal.results import ModalResult, ModeEstimate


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
        :func:`suggested_max_order`.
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
    if orders is None:
        orders = range(2, suggested_max_order(Hb) + 1)
    modal = identify_plscf(f[mask], Hb, band_hz=band, orders=orders)
    modes = tuple(_rescaled(m, scale) for m in modal.modes)
    return FrfModes(ModalResult(modes, modal.diagram, modal.rejected,
                                {**modal.settings, "row_normalised": normalise_rows,
                                 "reciprocal": reciprocal}),
                    tuple(dofs), reciprocal, (float(band[0]), float(band[1])), frfs)


def _rescaled(mode: ModeEstimate, scale: np.ndarray) -> ModeEstimate:
    shape = mode.shape * scale
    k = int(np.argmax(np.abs(shape)))
    shape = shape / np.linalg.norm(shape) * np.exp(-1j * np.angle(shape[k]))
    return dataclasses.replace(mode, shape=shape)
