"""What a design changes: mode sensitivities and the forced response in the operating band."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.design.problem import ModeSet
from hopperid.model import Model, assemble, build_basis, excitation_vector, frf

#: Frequencies of the forced-response grid across the operating band.
BAND_POINTS = 101


@dataclass(frozen=True)
class Sensitivity:
    """Mode sensitivities at a design point, per relative change of each parameter.

    Attributes
    ----------
    names : tuple of str
    frequency_hz : ndarray, shape (n_modes, p)
        ``d f_k / d ln v_j`` [Hz]: the shift of mode k for a 100 % (log) change of v_j.
    damping_ratio : ndarray, shape (n_modes, p)
        ``d zeta_k / d ln v_j`` [-].
    """

    names: tuple[str, ...]
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray


def sensitivity(modes: ModeSet, names: tuple[str, ...], values: np.ndarray) -> Sensitivity:
    """Sensitivities from a :class:`ModeSet` computed with gradients at ``values`` [SI]."""
    scale = np.asarray(values, float)[None, :]
    return Sensitivity(names, modes.frequency_hz[:, None] * modes.dlog_frequency * scale,
                       modes.ddamping_ratio * scale)


@dataclass(frozen=True)
class ForcedResponse:
    """Amplitude per newton of excitation at every generalized coordinate (the paper's
    Fig. 7), across the operating band.

    Attributes
    ----------
    excitation : str
    coordinates : tuple of str
    frequency_hz : ndarray, shape (n_f,)
    before, after : ndarray, shape (n_coordinates, n_f)
        ``|H|`` of the model and of the proposal [m/N for translations, rad/N rotations].
    """

    excitation: str
    coordinates: tuple[str, ...]
    frequency_hz: np.ndarray
    before: np.ndarray
    after: np.ndarray

    def peak(self, which: str) -> np.ndarray:
        """Largest amplitude over the band per coordinate, shape (n_coordinates,)."""
        return getattr(self, which).max(axis=1)


def band_grid(band_hz: tuple[float, float], points: int = BAND_POINTS) -> np.ndarray:
    """Frequencies across the band [Hz] (one point for a single operating frequency)."""
    lo, hi = band_hz
    return np.array([lo]) if lo == hi else np.linspace(lo, hi, points)


def amplitude(model: Model, frequency_hz: np.ndarray, excitation: str) -> np.ndarray:
    """``|H|`` from 1 N of ``excitation`` to every coordinate, shape (n, n_f)."""
    basis = build_basis(model)
    vector = excitation_vector(model, basis.chain, excitation)
    return np.abs(frf(assemble(model, basis), frequency_hz, vector, method="direct")[:, 0, :])


def forced_response(before: Model, after: Model, band_hz: tuple[float, float],
                    excitation: str | None = None) -> ForcedResponse | None:
    """Forced response of the model and of the proposal across the operating band.

    ``excitation`` defaults to the model's first (the magnet); None when it has none.
    """
    if not before.excitations:
        return None
    name = excitation or before.excitations[0].name
    f = band_grid(band_hz)
    coordinates = build_basis(before).chain.coordinates
    return ForcedResponse(name, coordinates, f, amplitude(before, f, name),
                          amplitude(after, f, name))


@dataclass(frozen=True)
class FreeVibration:
    """Free vibration after an impulse of the magnet (the paper's Figs. 5-7).

    Attributes
    ----------
    excitation : str
    coordinates : tuple of str
    time_s : ndarray, shape (n_t,)
    response : ndarray, shape (n_dof, n_t)
        Generalized coordinates after an impulse of 1 N s [m, rad].
    """

    excitation: str
    coordinates: tuple[str, ...]
    time_s: np.ndarray
    response: np.ndarray


def free_vibration(model: Model, duration_s: float, points: int = 801,
                   excitation: str | None = None) -> FreeVibration | None:
    """Free vibration of ``model`` after an impulse of 1 N s of ``excitation`` (default the
    first: the magnet) at ``t = 0``: the free response from ``q' = M^-1 Q`` by
    :func:`hopperid.model.response.simulate` (modal superposition of the state-space poles,
    ``x(t) = V e^{Lambda t} V^-1 [0; M^-1 Q]``, ``x = [q, q']``). None without an excitation.

    Parameters
    ----------
    model : Model
    duration_s : float
        Span of the time axis [s].
    points : int
        Time samples.
    excitation : str, optional
    """
    from hopperid.model.response import simulate

    if not model.excitations:
        return None
    name = excitation or model.excitations[0].name
    basis = build_basis(model)
    lm = assemble(model, basis)
    t = np.linspace(0.0, duration_s, points)
    impulse = excitation_vector(model, basis.chain, name)
    q = simulate(lm, t, qd0=np.linalg.solve(lm.M, impulse)).q
    return FreeVibration(name, lm.coordinates, t, q)
