"""FRF estimators H1, H2, Hv, coherence and the variance of H, from spectral matrices.

All functions take a :class:`~hopperid.frf.spectra.SpectralMatrices` from the one core in
:mod:`hopperid.frf.spectra`; :func:`frf_from_spectra` turns one into an
:class:`~hopperid.frf.result.FrfEstimate` and :func:`estimate_frf_random` is the Welch
(Hann, 50 % overlap) estimate for random excitation.

References
----------
J. S. Bendat, A. G. Piersol, *Random Data*, 4th ed., Wiley, 2010, sec. 7.3, 9.2 (random
errors of frequency response estimates), ch. 7 (multiple-input systems).
H. Vold, J. Crowley, G. T. Rocklin, "New ways of estimating frequency response functions",
Sound and Vibration 18 (1984) 34-38 (Hv).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.frf._checks import (
    band_mask,
    check_excitation,
    warn_low_coherence,
)
from hopperid.frf.result import FrfEstimate
from hopperid.frf.spectra import SpectralMatrices, cross_spectral_matrices

#: Estimator names accepted by :func:`frf_from_spectra`.
ESTIMATORS = ("H1", "H2", "Hv")


def _by_line(matrix: np.ndarray) -> np.ndarray:
    """``[a, b, f] -> [f, a, b]`` for batched linear algebra over the lines."""
    return np.moveaxis(matrix, -1, 0)


def _regularised_gxx(spectra: SpectralMatrices, unexcited: np.ndarray) -> np.ndarray:
    """``Gxx`` by line ``[f, in, in]`` with unexcited lines replaced by the identity."""
    gxx = _by_line(spectra.Gxx).copy()
    gxx[unexcited] = np.eye(gxx.shape[-1])
    return gxx


def input_unexcited_lines(spectra: SpectralMatrices, floor_db: float = -60.0) -> np.ndarray:
    """Lines where the smallest eigenvalue of ``Gxx`` is below ``floor_db`` [dB] of the peak.

    For one input this is its autospectrum; for several it also flags lines where the
    inputs are (nearly) fully correlated, so that ``Gxx`` cannot be inverted.
    """
    eigenvalues = np.linalg.eigvalsh(_by_line(spectra.Gxx))
    peak = float(np.max(eigenvalues[:, -1]))
    return eigenvalues[:, 0] <= peak * 10.0 ** (floor_db / 10.0)


def h1(spectra: SpectralMatrices, unexcited: np.ndarray | None = None) -> np.ndarray:
    """H1 estimate ``H = Gyx Gxx^-1`` [output/input unit], shape ``(n_out, n_in, n_freq)``.

    Unbiased by output noise; multi-input. Lines in ``unexcited`` (default: those of
    :func:`input_unexcited_lines`) are returned as 0.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    unexcited : ndarray of bool, shape (n_freq,), optional
        Lines without excitation; default :func:`input_unexcited_lines`.
    """
    unexcited = input_unexcited_lines(spectra) if unexcited is None else unexcited
    gxx = _regularised_gxx(spectra, unexcited)
    gyx = _by_line(spectra.Gyx)  # [f, out, in]
    # H Gxx = Gyx  <=>  Gxx^T H^T = Gyx^T
    h_t = np.linalg.solve(np.swapaxes(gxx, 1, 2), np.swapaxes(gyx, 1, 2))
    h = np.moveaxis(np.swapaxes(h_t, 1, 2), 0, -1)
    h[..., unexcited] = 0.0
    return h


def h2(spectra: SpectralMatrices, unexcited: np.ndarray | None = None) -> np.ndarray:
    """H2 estimate ``H = Gyy / Gxy`` for a single input; unbiased by input noise.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    unexcited : ndarray of bool, shape (n_freq,), optional
        Lines without excitation; default :func:`input_unexcited_lines`.

    Raises
    ------
    IdentificationError
        With more than one input (H2 is not defined for several inputs).
    """
    if spectra.Gxx.shape[0] != 1:
        raise IdentificationError(
            f"H2 needs a single input; got n_in={spectra.Gxx.shape[0]} (use H1 or Hv)"
        )
    unexcited = input_unexcited_lines(spectra) if unexcited is None else unexcited
    gxy = np.conj(spectra.Gyx[:, 0, :])
    safe = np.where(np.abs(gxy) > 0, gxy, 1.0)
    h = (spectra.Gyy / safe)[:, np.newaxis, :]
    h[..., unexcited | np.all(np.abs(gxy) == 0, axis=0)] = 0.0
    return h


def hv(spectra: SpectralMatrices, unexcited: np.ndarray | None = None) -> np.ndarray:
    """Hv (total least squares) estimate, multi-input, from the eigenvector of the smallest
    eigenvalue of ``[[Gxx, Gxy], [Gyx, Gyy]]`` per output and line.

    With equal noise on inputs and output ``[-H, 1] [x; y] = 0``, so that eigenvector is
    ``v = [-H^H; 1]`` up to scale and ``H = -conj(v_x / v_y)``.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    unexcited : ndarray of bool, shape (n_freq,), optional
        Lines without excitation; default :func:`input_unexcited_lines`.
    """
    unexcited = input_unexcited_lines(spectra) if unexcited is None else unexcited
    n_out, n_in, n_freq = spectra.Gyx.shape
    c = np.empty((n_out, n_freq, n_in + 1, n_in + 1), dtype=complex)
    c[:, :, :n_in, :n_in] = _by_line(spectra.Gxx)[np.newaxis]
    gyx = np.moveaxis(spectra.Gyx, -1, 1)  # [out, f, in]
    c[:, :, n_in, :n_in] = gyx
    c[:, :, :n_in, n_in] = gyx.conj()
    c[:, :, n_in, n_in] = spectra.Gyy
    _, vectors = np.linalg.eigh(c)
    v = vectors[..., 0]  # [out, f, in + 1]
    v_y = np.where(np.abs(v[..., n_in]) > 0, v[..., n_in], 1.0)
    h = -np.conj(v[..., :n_in] / v_y[..., np.newaxis])  # [out, f, in]
    h = np.moveaxis(h, 1, -1)
    h[..., unexcited] = 0.0
    return h


def ordinary_coherence(spectra: SpectralMatrices) -> np.ndarray:
    """Ordinary coherence ``|Gyx|^2 / (Gxx Gyy)`` [-], shape ``(n_out, n_in, n_freq)``.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    """
    gxx = np.real(np.diagonal(spectra.Gxx, axis1=0, axis2=1)).T  # [in, f]
    denominator = gxx[np.newaxis] * spectra.Gyy[:, np.newaxis]
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma2 = np.abs(spectra.Gyx) ** 2 / denominator
    return np.clip(np.nan_to_num(gamma2, nan=0.0), 0.0, 1.0)


def multiple_coherence(
    spectra: SpectralMatrices, unexcited: np.ndarray | None = None
) -> np.ndarray:
    """Multiple coherence ``Gyx Gxx^-1 Gxy / Gyy`` of each output [-], shape ``(n_out, n_freq)``.

    Equal to the ordinary coherence for one input; 0 on ``unexcited`` lines.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    unexcited : ndarray of bool, shape (n_freq,), optional
        Lines without excitation; default :func:`input_unexcited_lines`.
    """
    h = h1(spectra, unexcited)
    explained = np.real(np.einsum("oif,oif->of", h, spectra.Gyx.conj()))
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma2 = explained / spectra.Gyy
    return np.clip(np.nan_to_num(gamma2, nan=0.0), 0.0, 1.0)


def frf_variance(spectra: SpectralMatrices, unexcited: np.ndarray | None = None) -> np.ndarray:
    """Variance of ``|H|`` from the residual spectrum and the number of averages.

    ``var[o, i] = Gnn_o [Gxx^-1]_ii / (2 (n_eff - n_in))`` with ``Gnn_o = (1 - g2_o) Gyy_o``
    the output noise spectrum left by the multiple coherence ``g2_o``: the least-squares
    covariance of ``H`` with the residual's degrees of freedom. For one input it is
    Bendat & Piersol's ``var|H| / |H|^2 = (1 - g2) / (2 (n - 1) g2)``. ``inf`` where
    ``n_eff <= n_in`` (one whole record: coherence is 1 by construction) or unexcited.

    Parameters
    ----------
    spectra : SpectralMatrices
        Averaged spectral matrices from :mod:`hopperid.frf.spectra`.
    unexcited : ndarray of bool, shape (n_freq,), optional
        Lines without excitation; default :func:`input_unexcited_lines`.
    """
    unexcited = input_unexcited_lines(spectra) if unexcited is None else unexcited
    n_in = spectra.Gxx.shape[0]
    dof = spectra.effective_averages - n_in
    if dof <= 0:
        return np.full(spectra.Gyx.shape, np.inf)
    gnn = np.maximum(spectra.Gyy * (1.0 - multiple_coherence(spectra, unexcited)), 0.0)  # [out, f]
    inverse = np.linalg.inv(_regularised_gxx(spectra, unexcited))  # [f, in, in]
    diagonal = np.real(np.diagonal(inverse, axis1=1, axis2=2)).T  # [in, f]
    variance = gnn[:, np.newaxis, :] * diagonal[np.newaxis] / (2.0 * dof)
    variance[..., unexcited] = np.inf
    return variance


def coherence_variance(H: np.ndarray, coherence: np.ndarray, n_averages: float | None,
                       n_inputs: int = 1) -> np.ndarray:
    """Variance of ``H`` from its coherence, the one formula every stage uses.

    ``var = |H|^2 (1 - g2) / (2 (n - n_in) g2)``. Derivation: H1 is the least-squares fit of
    ``n`` averaged segments with ``n_in`` inputs, so the residual (output noise,
    ``Gnn = (1 - g2) Gyy``) keeps ``n - n_in`` complex degrees of freedom, and
    ``var H = Gnn / (2 (n - n_in) Gxx)``; with ``|H|^2 = g2 Gyy / Gxx`` this is the formula
    above (Bendat & Piersol's ``(1 - g2) / (2 (n - 1) g2)`` for one input). For one input it
    equals :func:`frf_variance` exactly; for several it uses the multiple coherence in place
    of the diagonal of ``Gxx^-1`` (exact with uncorrelated inputs of equal power).

    Parameters
    ----------
    H : ndarray, complex
        FRF [output unit / input unit], any shape.
    coherence : ndarray
        Multiple coherence [-], broadcastable to ``H`` (clipped to ``[1e-12, 1 - 1e-9]``).
    n_averages : float or None
        Averages behind each line (``n``; effective, so not always whole). None: the variance of one degree of freedom,
        for relative line weights only.
    n_inputs : int
        Inputs fitted together (``n_in``).

    Returns
    -------
    ndarray, float
        Variance of ``H`` [(output unit / input unit)^2], shape of ``H``; ``inf`` where
        ``n <= n_in`` (the coherence is 1 by construction).
    """
    h2 = np.abs(np.asarray(H)) ** 2
    dof = 1.0 if n_averages is None else float(n_averages) - n_inputs
    if dof <= 0:
        return np.full(h2.shape, np.inf)
    g2 = np.clip(np.asarray(coherence, dtype=float), 1e-12, 1.0 - 1e-9)
    return h2 * (1.0 - g2) / (2.0 * dof * g2)


def frf_from_spectra(
    spectra: SpectralMatrices,
    estimator: str = "H1",
    *,
    frequency_range_hz: tuple[float, float] | None = None,
    excitation_floor_db: float = -60.0,
    min_coherence: float = 0.5,
    settings: Mapping[str, Any] | None = None,
    exponential_window_tau_s: float | None = None,
) -> FrfEstimate:
    """Turn spectral matrices into an :class:`FrfEstimate` with coherence and variance.

    Parameters
    ----------
    spectra : SpectralMatrices
        From :func:`~hopperid.frf.spectra.cross_spectral_matrices` or the hammer stage.
    estimator : {"H1", "H2", "Hv"}
        H1 (output noise), H2 (input noise, one input), Hv (noise on both).
    frequency_range_hz : (float, float), optional
        Band kept [Hz]; lines outside are dropped (counted in ``settings``) and unexcited
        lines inside raise :class:`IdentificationError`. Default: all lines, with a
        warning naming the unexcited bands.
    excitation_floor_db : float
        Input power below this many dB of its peak counts as no excitation [dB].
    min_coherence : float
        Multiple coherence under which a warning names the output and band [-].
    settings : Mapping, optional
        Extra settings recorded in the result.
    exponential_window_tau_s : float, optional
        Time constant [s] of an exponential window applied to the segments (hammer).
    """
    if estimator not in ESTIMATORS:
        raise IdentificationError(f"{estimator=} must be one of {ESTIMATORS}")
    unexcited = input_unexcited_lines(spectra, excitation_floor_db)
    check_excitation(spectra.frequency_hz, unexcited, frequency_range_hz, excitation_floor_db)
    h = {"H1": h1, "H2": h2, "Hv": hv}[estimator](spectra, unexcited)
    coherence = multiple_coherence(spectra, unexcited)
    variance = frf_variance(spectra, unexcited)
    keep = band_mask(spectra.frequency_hz, frequency_range_hz)
    warn_low_coherence(
        spectra.frequency_hz[keep], coherence[:, keep], ~unexcited[keep], min_coherence
    )
    recorded = dict(spectra.settings) | dict(settings or {})
    recorded |= dict(
        frequency_range_hz=frequency_range_hz,
        n_lines_outside_range=int((~keep).sum()),
        n_lines_unexcited=int(unexcited[keep].sum()),
        excitation_floor_db=excitation_floor_db,
        min_coherence=min_coherence,
        effective_averages=spectra.effective_averages,
    )
    return FrfEstimate(
        frequency_hz=spectra.frequency_hz[keep],
        H=h[..., keep],
        coherence=coherence[:, keep],
        n_averages=spectra.n_averages,
        H_variance=variance[..., keep],
        estimator=estimator,
        window=spectra.window,
        settings=recorded,
        exponential_window_tau_s=exponential_window_tau_s,
    )


def estimate_frf_random(
    inputs: np.ndarray,
    outputs: np.ndarray,
    sample_rate_hz: float,
    *,
    estimator: str = "H1",
    nperseg: int | None = None,
    noverlap: int | None = None,
    window: str | tuple | np.ndarray = "hann",
    detrend: str | bool = "constant",
    **options: Any,
) -> FrfEstimate:
    """Welch-averaged FRF for random excitation (default Hann, 50 % overlap).

    Parameters
    ----------
    inputs : array_like, shape (n_in, n_samples)
        Excitation records [input unit], e.g. force [N]; several simultaneous,
        uncorrelated inputs are solved by multi-input H1/Hv.
    outputs : array_like, shape (n_out, n_samples)
        Responses [output unit], e.g. acceleration [m/s^2].
    sample_rate_hz : float
        Sampling rate [Hz].
    estimator : {"H1", "H2", "Hv"}
        See :func:`frf_from_spectra`.
    nperseg : int, optional
        Segment length [samples]; default an eighth of the record (about 15 averages).
    noverlap : int, optional
        Overlap [samples]; default ``nperseg // 2``.
    window, detrend
        As :func:`~hopperid.frf.spectra.cross_spectral_matrices`.
    **options
        ``frequency_range_hz``, ``excitation_floor_db``, ``min_coherence`` of
        :func:`frf_from_spectra`.

    Returns
    -------
    FrfEstimate
    """
    n = np.shape(inputs)[-1]
    nperseg = max(n // 8, 1) if nperseg is None else nperseg
    spectra = cross_spectral_matrices(
        inputs,
        outputs,
        sample_rate_hz,
        nperseg=nperseg,
        noverlap=noverlap,
        window=window,
        detrend=detrend,
    )
    return frf_from_spectra(spectra, estimator, settings=dict(excitation="random"), **options)
