"""M, B and C by Lagrange's equations of the second kind (the paper's eqs. 14-21).

The energies are quadratic forms of the exact rest Jacobians of :mod:`kinematics`:

- kinetic energy (eq. 14): ``T = 1/2 sum_i (m_i V_Ci^T V_Ci + Omega_i^T J_i Omega_i)``, so
  ``M = sum_i m_i Jv_i^T Jv_i + Jw_i^T J_i Jw_i`` (eq. 15);
- potential energy (eq. 16): elastic ``1/2 c (delta r)^2`` per element axis plus the weights
  ``m_i g z_Ci(q)``, so ``C = sum c D^T D + sum_i m_i g d^2 z_Ci / dq^2`` (eq. 17), with the
  paper's transforms (z up, gravity along -z, the springs unstressed at rest);
- dissipation (eq. 18): ``R = 1/2 b (delta v)^2``, so ``B = sum b D^T D`` (eq. 19).

Every matrix is linear in the physical parameters, so the model is assembled from a basis
of unit matrices computed once per geometry; the same basis gives the exact derivatives
of M, B and C with respect to any parameter (used by the updating stage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.model.kinematics import Chain, angular_jacobian, build_chain, point_hessian, \
    point_jacobian
from hopperid.model.parameters import Target, resolve
from hopperid.model.spec import AXES, Model

_INERTIA_SIGN = {"xx": ((0, 0),), "yy": ((1, 1),), "zz": ((2, 2),),
                 "xy": ((0, 1), (1, 0)), "xz": ((0, 2), (2, 0)), "yz": ((1, 2), (2, 1))}


@dataclass(frozen=True)
class LinearModel:
    """The linear equations of motion ``M q'' + B q' + C q = Q`` (the paper's eq. 21).

    Attributes
    ----------
    coordinates : tuple of str
        Names of the generalized coordinates, in matrix order.
    M : ndarray, shape (n, n)
        Mass matrix [kg, kg m, kg m^2].
    B : ndarray, shape (n, n)
        Damping matrix [N s/m, N s, N m s].
    C : ndarray, shape (n, n)
        Stiffness matrix [N/m, N, N m].
    """

    coordinates: tuple[str, ...]
    M: np.ndarray
    B: np.ndarray
    C: np.ndarray


@dataclass(frozen=True)
class Basis:
    """Unit matrices of which M, B and C are linear combinations.

    Attributes
    ----------
    chain : Chain
    mass : ndarray, shape (n_bodies, n, n)
        ``Jv^T Jv`` of each body's mass centre (M per kg).
    inertia : ndarray, shape (n_bodies, 6, n, n)
        ``Jw^T E Jw`` per inertia entry xx, yy, zz, xy, xz, yz (M per kg m^2).
    weight : ndarray, shape (n_bodies, n, n)
        The weight's stiffness per kg per m/s^2 of gravity.
    element : ndarray, shape (n_elements, 3, n, n)
        ``D_a^T D_a`` per element and reference axis (C per N/m, B per N s/m).
    """

    chain: Chain
    mass: np.ndarray
    inertia: np.ndarray
    weight: np.ndarray
    element: np.ndarray


def _inertia_unit(key: str) -> np.ndarray:
    unit = np.zeros((3, 3))
    sign = 1.0 if key in ("xx", "yy", "zz") else -1.0
    for a, b in _INERTIA_SIGN[key]:
        unit[a, b] = sign
    return unit


def _body_basis(chain: Chain, model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n, nb = len(chain.coordinates), len(model.bodies)
    mass, inertia, weight = np.zeros((nb, n, n)), np.zeros((nb, 6, n, n)), np.zeros((nb, n, n))
    for i, body in enumerate(model.bodies):
        jv = point_jacobian(chain, body.name, np.asarray(body.mass_centre_m))
        jw = angular_jacobian(chain, body.name)
        mass[i] = jv.T @ jv
        for k, key in enumerate(_INERTIA_SIGN):
            inertia[i, k] = jw.T @ _inertia_unit(key) @ jw
        hz = point_hessian(chain, body.name, np.asarray(body.mass_centre_m))[2]
        weight[i] = 0.5 * (hz + hz.T)
    return mass, inertia, weight


def element_jacobian(chain: Chain, body: str, other: str, point_m: np.ndarray) -> np.ndarray:
    """Jacobian of an element's deformation (``body`` relative to ``other``), shape (3, n)."""
    return point_jacobian(chain, body, point_m) - point_jacobian(chain, other, point_m)


def build_basis(model: Model) -> Basis:
    """Derive the unit matrices of ``model``'s geometry (bodies, joints, attachment points).

    Parameters
    ----------
    model : Model
        The model file's content.
    """
    chain = build_chain(model)
    mass, inertia, weight = _body_basis(chain, model)
    n = len(chain.coordinates)
    element = np.zeros((len(model.elements), 3, n, n))
    for e, el in enumerate(model.elements):
        d = element_jacobian(chain, el.body, el.other, np.asarray(el.point_m))
        element[e] = np.einsum("ak,al->akl", d, d)
    return Basis(chain, mass, inertia, weight, element)


def _element_values(model: Model, attr: str) -> np.ndarray:
    values = np.zeros((len(model.elements), 3))
    for e, el in enumerate(model.elements):
        for axis, value in zip(el.axes, getattr(el, attr)):
            values[e, AXES.index(axis)] = value
    return values


def assemble(model: Model, basis: Basis | None = None) -> LinearModel:
    """Return M, B and C of ``model`` by Lagrange's equations.

    Parameters
    ----------
    model : Model
    basis : Basis, optional
        From :func:`build_basis` for the same geometry; pass it to assemble many parameter
        variants quickly.
    """
    basis = build_basis(model) if basis is None else basis
    masses = np.array([b.mass_kg for b in model.bodies])
    inertias = np.array([[getattr(b.inertia_kg_m2, k) for k in _INERTIA_SIGN]
                         for b in model.bodies])
    m = np.einsum("i,ikl->kl", masses, basis.mass)
    m += np.einsum("ij,ijkl->kl", inertias, basis.inertia)
    c = np.einsum("ea,eakl->kl", _element_values(model, "stiffness_n_m"), basis.element)
    c += model.gravity_m_s2 * np.einsum("i,ikl->kl", masses, basis.weight)
    b = np.einsum("ea,eakl->kl", _element_values(model, "damping_n_s_m"), basis.element)
    return LinearModel(basis.chain.coordinates, m, b, c)


def _target_derivative(model: Model, basis: Basis, target: Target) -> tuple[np.ndarray, ...]:
    n = len(basis.chain.coordinates)
    zero = np.zeros((n, n))
    if target.kind == "element":
        axis = AXES.index(model.elements[target.index].axes[target.axis])
        unit = basis.element[target.index, axis]
        return (zero, zero, unit) if target.attr == "c" else (zero, unit, zero)
    if target.attr == "m":
        dm = basis.mass[target.index]
        per_kg = model.bodies[target.index].inertia_per_kg_m2
        if per_kg is not None:
            dm = dm + sum(getattr(per_kg, key) * basis.inertia[target.index, k]
                          for k, key in enumerate(_INERTIA_SIGN))
        return dm, zero, model.gravity_m_s2 * basis.weight[target.index]
    key = target.attr.removeprefix("J_")
    return basis.inertia[target.index, list(_INERTIA_SIGN).index(key)], zero, zero


def parameter_derivative(model: Model, basis: Basis, name: str) -> tuple[np.ndarray, ...]:
    """Exact derivatives ``(dM, dB, dC)`` with respect to parameter ``name`` (SI units).

    Parameters
    ----------
    model : Model
        The model.
    basis : Basis
        Its unit matrices (:func:`build_basis`).
    name : str
        A parameter name.
    """
    parts = [_target_derivative(model, basis, t) for t in resolve(model, name)]
    return tuple(sum(p[k] for p in parts) for k in range(3))  # type: ignore[return-value]


def generalized_force(chain: Chain, body: str, point_m: np.ndarray, direction: np.ndarray,
                      reaction_body: str = "ground") -> np.ndarray:
    """Generalized force vector of a unit force (1 N) along ``direction`` at a body point.

    With ``reaction_body`` the opposite force acts on that body at the same point (a force
    between two bodies, e.g. the electromagnet: the paper's eq. 20). Shape (n,) [N, N m].

    Parameters
    ----------
    chain : Chain
        The model's kinematic chain.
    body : str
        The body the force acts on.
    point_m : ndarray, shape (3,)
        Point of application in the reference frame at rest [m].
    direction : ndarray, shape (3,)
        Force direction in reference axes (a unit vector for 1 N).
    reaction_body : str
        The body the opposite force acts on (``"ground"``: none).
    """
    d = element_jacobian(chain, body, reaction_body, point_m)
    return d.T @ np.asarray(direction, dtype=float)
