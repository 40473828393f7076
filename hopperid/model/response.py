"""Responses of the linear model: FRFs, time responses and a state-space export.

Inputs are generalized-force vectors (columns of ``Q[n_dof, n_in]``, e.g. from
:func:`excitation_vector` or a force at a body point); outputs are rows of an output map
``Phi[n_out, n_dof]`` (coordinates or body-point displacements along axes). FRFs are
``H[output, input, frequency]`` with time dependence ``exp(+i omega t)``; see
``docs/conventions.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.model.kinematics import Chain, point_jacobian
from hopperid.model.lagrange import LinearModel, generalized_force
from hopperid.model.poles import state_matrix
from hopperid.model.spec import AXES, Model

#: The power of ``i omega`` that turns a receptance into each kind of FRF.
FRF_POWER = {"receptance": 0, "mobility": 1, "accelerance": 2}
FRF_KINDS = tuple(FRF_POWER)


# ------------------------------------------------------------------ input and output maps

def excitation_vector(model: Model, chain: Chain, name: str) -> np.ndarray:
    """Generalized force of 1 N of the model file's excitation ``name``, shape (n,).

    Parameters
    ----------
    model : Model
        The model file's content.
    chain : Chain
        Its kinematic chain (:func:`build_chain`).
    name : str
        An ``[[excitation]]`` name of the model file.
    """
    exc = model.excitation(name)
    return generalized_force(chain, exc.body, np.asarray(exc.point_m),
                             np.asarray(exc.direction), exc.reaction_body)


def coordinate_outputs(lm: LinearModel, names: Sequence[str] | None = None) -> np.ndarray:
    """Output map selecting generalized coordinates (all by default), shape (n_out, n).

    Parameters
    ----------
    lm : LinearModel
        The assembled model.
    names : sequence of str, optional
        Coordinate names (``"x1"``, ``"theta_y1"`` ...); all by default.
    """
    names = lm.coordinates if names is None else names
    unknown = [c for c in names if c not in lm.coordinates]
    if unknown:
        raise KeyError(f"unknown coordinate {unknown[0]!r}; coordinates: "
                       f"{', '.join(lm.coordinates)}")
    return np.eye(len(lm.coordinates))[[lm.coordinates.index(c) for c in names]]


def point_outputs(chain: Chain, body: str, point_m: Sequence[float],
                  axes: Sequence[str] = AXES) -> np.ndarray:
    """Output map of a body point's displacement along reference axes, (len(axes), n).

    Axes may carry a sign (``"-y"``) for a sensor mounted the other way round.

    Parameters
    ----------
    chain : Chain
        The model's kinematic chain.
    body : str
        The body the point belongs to.
    point_m : sequence of float
        The point's position in the reference frame at rest [m].
    axes : sequence of str
        Reference axes, optionally signed (``"-y"``).
    """
    jac = point_jacobian(chain, body, np.asarray(point_m, dtype=float))
    rows = []
    for axis in axes:
        sign, k = signed_axis(axis)
        rows.append(sign * jac[k])
    return np.array(rows)


def signed_axis(axis: str) -> tuple[float, int]:
    """``"x"``, ``"-y"``, ... -> (sign, index of the reference axis)."""
    sign, name = (-1.0, axis[1:]) if axis.startswith("-") else (1.0, axis.lstrip("+"))
    if name not in AXES:
        raise ValueError(f"axis {axis!r} is not one of x, y, z, -x, -y, -z")
    return sign, AXES.index(name)


# ------------------------------------------------------------------ FRFs

@dataclass(frozen=True)
class ModalDecomposition:
    """Eigen-decomposition of the first-order form ``x' = A x + Bu u``, ``x = [q, q']``.

    Attributes
    ----------
    poles : ndarray, shape (2n,)
        Eigenvalues of A [rad/s].
    right : ndarray, shape (2n, 2n)
        Right eigenvectors (columns).
    left_m_inv : ndarray, shape (2n, n)
        ``right^-1 [0; M^-1]``: maps a generalized force to modal inputs.
    """

    poles: np.ndarray
    right: np.ndarray
    left_m_inv: np.ndarray


def decompose(lm: LinearModel) -> ModalDecomposition:
    """Return the modal decomposition used by the fast FRF and the time responses."""
    n = len(lm.coordinates)
    poles, right = np.linalg.eig(state_matrix(lm.M, lm.B, lm.C))
    m_inv = np.vstack([np.zeros((n, n)), np.linalg.inv(lm.M)])
    return ModalDecomposition(poles, right, np.linalg.solve(right, m_inv))


def convert_frf(H: np.ndarray, frequency_hz: np.ndarray, kind: str, to: str, *,
                name: str = "kind", error: type[Exception] = ValueError) -> np.ndarray:
    """An FRF of one kind as another: ``H (i omega)^(p_to - p_kind)``, ``p`` 0 for
    receptance, 1 for mobility, 2 for accelerance (the one FRF type conversion: the
    model's FRFs, peak picking, the universal files' identification).

    Parameters
    ----------
    H : ndarray, shape (..., n_f)
        FRFs of kind ``kind``, frequency last.
    frequency_hz : ndarray, shape (n_f,)
        Frequency lines [Hz].
    kind, to : {"receptance", "mobility", "accelerance"}
        The kind of ``H`` and the kind wanted.
    name, error
        The argument a bad kind is named as, and what is raised for it.

    Returns
    -------
    ndarray
        ``H`` itself when the kinds agree.
    """
    for k in (kind, to):
        if k not in FRF_POWER:
            raise error(f"{name}={k!r} must be one of {', '.join(FRF_KINDS)}")
    power = FRF_POWER[to] - FRF_POWER[kind]
    return H * (2j * np.pi * np.asarray(frequency_hz)) ** power if power else H


def frf(lm: LinearModel, frequency_hz: np.ndarray, inputs: np.ndarray,
        outputs: np.ndarray | None = None, kind: str = "receptance",
        method: str = "modal", decomposition: ModalDecomposition | None = None) -> np.ndarray:
    """FRFs of ``lm`` from generalized-force inputs to outputs, vectorized over frequency.

    Parameters
    ----------
    lm : LinearModel
    frequency_hz : array_like, shape (n_f,)
        Frequencies [Hz].
    inputs : array_like, shape (n, n_in) or (n,)
        Generalized-force vectors of unit inputs [N, N m per unit input].
    outputs : array_like, shape (n_out, n), optional
        Output map; the generalized coordinates by default.
    kind : {"receptance", "mobility", "accelerance"}
        Displacement [m/N], velocity [m/(N s)] or acceleration [m/(N s^2)] per input.
    method : {"modal", "direct"}
        ``"modal"``: superposition of the 2n complex modes (fast); ``"direct"``: a batched
        solve of the dynamic stiffness ``C - omega^2 M + i omega B`` at every frequency.
    decomposition : ModalDecomposition, optional
        Precomputed :func:`decompose` of ``lm`` for repeated modal calls.

    Returns
    -------
    ndarray, complex, shape (n_out, n_in, n_f)
    """
    q_in = np.asarray(inputs, dtype=float).reshape(len(lm.coordinates), -1)
    phi = np.eye(len(lm.coordinates)) if outputs is None else np.asarray(outputs, dtype=float)
    omega = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    if method == "direct":
        z = lm.C[None] - omega[:, None, None] ** 2 * lm.M[None] + 1j * omega[:, None, None] * lm.B
        h = phi @ np.linalg.solve(z, np.broadcast_to(q_in, (len(omega), *q_in.shape)))
        h = np.moveaxis(h, 0, -1)
    elif method == "modal":
        dec = decompose(lm) if decomposition is None else decomposition
        n = len(lm.coordinates)
        left = phi @ dec.right[:n]                     # (n_out, 2n)
        right = dec.left_m_inv @ q_in                  # (2n, n_in)
        g = 1.0 / (1j * omega[None, :] - dec.poles[:, None])   # (2n, n_f)
        h = np.einsum("or,ri,rf->oif", left, right, g, optimize=True)
    else:
        raise ValueError(f"{method=} must be 'modal' or 'direct'")
    return convert_frf(h, frequency_hz, "receptance", kind)


# ------------------------------------------------------------------ time responses

@dataclass(frozen=True)
class TimeResponse:
    """Generalized displacements, velocities and accelerations at the sample times.

    Attributes
    ----------
    time_s : ndarray, shape (n_t,)
    q, qd, qdd : ndarray, shape (n, n_t)
        [m, rad], [m/s, rad/s], [m/s^2, rad/s^2].
    """

    time_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def _uniform_step(time_s: np.ndarray) -> float:
    steps = np.diff(time_s)
    if len(time_s) < 2 or np.any(steps <= 0) or np.ptp(steps) > 1e-9 * steps.mean():
        raise ValueError("time_s must be uniformly spaced and increasing "
                         f"({len(time_s)} samples, steps {steps.min(initial=0):g} to "
                         f"{steps.max(initial=0):g} s)")
    return float(steps.mean())


def _foh_modal_response(poles: np.ndarray, g: np.ndarray, h: float) -> np.ndarray:
    """Exact modal response to inputs ``g[r, k]`` linear between samples (first-order hold),
    from rest at the first sample."""
    from scipy.signal import lfilter

    e = np.exp(poles * h)
    beta1 = (e - 1 - poles * h) / (poles ** 2 * h)
    beta0 = (e - 1) / poles - beta1
    out = np.empty_like(g, dtype=complex)
    for r in range(len(poles)):
        # the filter's state starts at -beta1 g[r, 0]: the response is 0 at the first sample
        out[r] = lfilter([beta1[r], beta0[r]], [1.0, -e[r]], g[r], zi=[-beta1[r] * g[r, 0]])[0]
    return out


def simulate(lm: LinearModel, time_s: np.ndarray, force: np.ndarray | None = None,
             inputs: np.ndarray | None = None, q0: np.ndarray | None = None,
             qd0: np.ndarray | None = None) -> TimeResponse:
    """Free and forced time response, exact for forces linear between samples.

    The free part is the modal closed form of the paper's eq. 22 (each mode
    ``exp(lambda_r t)``); the forced part integrates each mode exactly under a first-order
    hold of the force (an exact state-space discretization).

    Parameters
    ----------
    lm : LinearModel
    time_s : array_like, shape (n_t,)
        Uniformly spaced sample times [s]; the initial state is at ``time_s[0]``.
    force : array_like, shape (n_in, n_t), optional
        Input signals [N]; zero by default.
    inputs : array_like, shape (n, n_in), optional
        Generalized-force vectors of the inputs (required with ``force``).
    q0, qd0 : array_like, shape (n,), optional
        Initial displacements and velocities; zero by default.
    """
    t = np.asarray(time_s, dtype=float)
    h = _uniform_step(t)
    n = len(lm.coordinates)
    dec = decompose(lm)
    x0 = np.concatenate([np.zeros(n) if q0 is None else q0, np.zeros(n) if qd0 is None else qd0])
    # x is real: a conjugate pair of poles adds twice the real part of one of them
    half = dec.poles.imag >= 0
    poles = dec.poles[half]
    z = np.zeros((len(poles), len(t)), dtype=complex)
    if np.any(x0):
        z += np.linalg.solve(dec.right, x0)[half, None] * np.exp(np.outer(poles, t - t[0]))
    gq = np.zeros((n, len(t)))
    if force is not None:
        if inputs is None:
            raise ValueError("inputs (generalized-force vectors) are required with force")
        gq = np.asarray(inputs, float).reshape(n, -1) @ np.atleast_2d(force)
        z += _foh_modal_response(poles, dec.left_m_inv[half] @ gq, h)
    x = (dec.right[:, half] @ (np.where(poles.imag > 0, 2.0, 1.0)[:, None] * z)).real
    qdd = np.linalg.solve(lm.M, gq - lm.B @ x[n:] - lm.C @ x[:n])
    return TimeResponse(t, x[:n], x[n:], qdd)


def harmonic_response(lm: LinearModel, frequency_hz: float, amplitude: np.ndarray,
                      time_s: np.ndarray) -> np.ndarray:
    """Steady state under ``Q sin(2 pi f t)`` (the forced term of eq. 22), shape (n, n_t).

    Parameters
    ----------
    lm : LinearModel
        The assembled model.
    frequency_hz : float
        Forcing frequency [Hz].
    amplitude : ndarray, shape (n,)
        Generalized force amplitude ``Q`` [N, N m].
    time_s : ndarray, shape (n_t,)
        Times [s].
    """
    h = frf(lm, np.array([frequency_hz]), np.asarray(amplitude, float), method="direct")[:, 0, 0]
    return np.imag(h[:, None] * np.exp(2j * np.pi * frequency_hz * np.asarray(time_s))[None])


# ------------------------------------------------------------------ python-control export

def to_statespace(lm: LinearModel, inputs: dict[str, np.ndarray],
                  outputs: dict[str, np.ndarray] | None = None, kind: str = "receptance"):
    """Export as ``control.StateSpace`` with named inputs, outputs and states.

    Parameters
    ----------
    lm : LinearModel
        The assembled model (M, B, C).
    inputs : dict of name -> ndarray, shape (n,)
        Generalized-force vectors [per N].
    outputs : dict of name -> ndarray, shape (n,), optional
        Output rows (displacements); every coordinate by default.
    kind : {"receptance", "mobility", "accelerance"}
        Displacement, velocity or acceleration outputs.
    """
    import control

    n = len(lm.coordinates)
    if outputs is None:
        outputs = {c: row for c, row in zip(lm.coordinates, np.eye(n))}
    a = state_matrix(lm.M, lm.B, lm.C)
    m_inv = np.linalg.inv(lm.M)
    q_in = np.column_stack([inputs[k] for k in inputs])
    b = np.vstack([np.zeros((n, q_in.shape[1])), m_inv @ q_in])
    phi = np.array([outputs[k] for k in outputs])
    if kind == "receptance":
        c, d = np.hstack([phi, np.zeros_like(phi)]), np.zeros((len(phi), q_in.shape[1]))
    elif kind == "mobility":
        c, d = np.hstack([np.zeros_like(phi), phi]), np.zeros((len(phi), q_in.shape[1]))
    elif kind == "accelerance":
        c, d = phi @ a[n:], phi @ m_inv @ q_in
    else:
        raise ValueError(f"{kind=} must be one of {', '.join(FRF_KINDS)}")
    states = [*lm.coordinates, *(f"d{c}" for c in lm.coordinates)]
    return control.ss(a, b, c, d, inputs=list(inputs), outputs=list(outputs), states=states)
