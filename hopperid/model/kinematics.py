"""Kinematics with homogeneous transforms, as in the paper's eqs. 1-13.

Each body's frame is placed in the reference frame by a chain of joint transforms,
``A_i^0 = A_parent^0 . A_i^parent`` (eq. 5). A free joint is ``At . Au`` (eqs. 2-4): a
translation by the rest offset plus ``(x, y, z)`` times the small-rotation matrix ``Au``
of eq. 4; a prismatic joint is a translation along one parent axis (eq. 6). Velocities are
``sum_k dA/dq_k qdot_k r`` (eqs. 9-10) and angular velocities the rotation generators
(eqs. 11-13, at the rest state). Derivatives are exact (the product rule on the chain);
nothing is differenced numerically.

Body frames are parallel to the reference frame at rest; points are given in the
reference frame at rest, which is body 1's frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.model.spec import AXES, GROUND, Body, Model

#: A free joint's coordinates: (name stem, rotation, axis), translations first.
_FREE_DOFS = tuple((f"theta_{a}" if rotation else a, rotation, a)
                   for rotation in (False, True) for a in AXES)


@dataclass(frozen=True)
class Coordinate:
    """What one generalized coordinate moves.

    Attributes
    ----------
    name : str
        ``"x1"``, ``"theta_y1"``, ``"x2"``, ...
    body : str
        The body whose joint adds it.
    joint : str
        That joint's kind (``"free"``, ``"prismatic"``).
    rotation : bool
        A rotation [rad] about ``axis`` (else a translation [m] along it).
    axis : str
        ``"x"``, ``"y"`` or ``"z"`` of the parent frame.
    """

    name: str
    body: str
    joint: str
    rotation: bool
    axis: str


@dataclass(frozen=True)
class Chain:
    """The rest transforms of every body and their exact derivatives at ``q = 0``.

    Attributes
    ----------
    coordinates : tuple of str
        Generalized-coordinate names, e.g. ``("x1", ..., "theta_z1", "x2")``.
    rest : ndarray, shape (n_bodies, 4, 4)
        ``A_i^0`` at ``q = 0``.
    d1 : ndarray, shape (n_bodies, n, 4, 4)
        ``dA_i^0 / dq_k`` at ``q = 0``.
    d2 : ndarray, shape (n_bodies, n, n, 4, 4)
        ``d^2 A_i^0 / dq_j dq_k`` at ``q = 0``.
    body_names : tuple of str
    """

    coordinates: tuple[str, ...]
    rest: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    body_names: tuple[str, ...]

    def index(self, body: str) -> int:
        """Return the index of ``body`` (``-1`` for ground)."""
        return -1 if body == GROUND else self.body_names.index(body)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _translation(offset: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = offset
    return out


def joint_dofs(body: Body, number: int) -> tuple[Coordinate, ...]:
    """Return the coordinates a body's joint adds (``number`` is 1-based)."""
    if body.joint == "free":
        return tuple(Coordinate(f"{stem}{number}", body.name, body.joint, rotation, axis)
                     for stem, rotation, axis in _FREE_DOFS)
    if body.joint == "prismatic":
        return (Coordinate(f"{body.axis}{number}", body.name, body.joint, False, body.axis),)
    return ()


def joint_coordinates(body: Body, number: int) -> tuple[str, ...]:
    """Return the coordinate names a body's joint adds (``number`` is 1-based)."""
    return tuple(c.name for c in joint_dofs(body, number))


def model_coordinates(model: Model) -> tuple[Coordinate, ...]:
    """Every generalized coordinate of ``model`` with what it moves, in matrix order
    (that of :attr:`Chain.coordinates`)."""
    return tuple(c for number, body in enumerate(model.bodies, start=1)
                 for c in joint_dofs(body, number))


def joint_transform(body: Body, parent_origin: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The paper's joint transform ``A_i^parent`` (eqs. 3-4 and 6) at joint coordinates ``q``.

    Parameters
    ----------
    body : Body
    parent_origin : ndarray, shape (3,)
        The parent frame's origin at rest [m].
    q : ndarray
        The joint's coordinates: 6 for a free joint (x, y, z [m], theta_x, theta_y,
        theta_z [rad]), 1 for a prismatic joint [m], 0 for a fixed one.
    """
    offset = np.asarray(body.origin_m) - parent_origin
    if body.joint == "free":
        au = np.eye(4)
        au[:3, :3] += _skew(q[3:6])  # eq. 4: the first-order rotation matrix
        return _translation(offset + q[:3]) @ au
    if body.joint == "prismatic":
        return _translation(offset + q[0] * np.eye(3)[AXES.index(body.axis)])
    return _translation(offset)


def _joint_derivatives(body: Body) -> np.ndarray:
    """``dA_i^parent / dq`` for each of the joint's coordinates (constant: eqs. 3-6 are linear)."""
    if body.joint == "free":
        out = np.zeros((6, 4, 4))
        for k in range(3):
            out[k, k, 3] = 1.0
            out[3 + k, :3, :3] = _skew(np.eye(3)[k])
        return out
    if body.joint == "prismatic":
        out = np.zeros((1, 4, 4))
        out[0, AXES.index(body.axis), 3] = 1.0
        return out
    return np.zeros((0, 4, 4))


def build_chain(model: Model) -> Chain:
    """Return the rest transforms and their exact first and second derivatives.

    The second derivatives of one joint's transform vanish (eqs. 3, 4 and 6 are linear in
    their coordinates), so those of a body come from products of first derivatives of
    different joints along its chain.

    Parameters
    ----------
    model : Model
        The model (its bodies and joints).
    """
    coords: list[str] = []
    owner: list[tuple[int, int]] = []
    for number, body in enumerate(model.bodies, start=1):
        for j, name in enumerate(joint_coordinates(body, number)):
            coords.append(name)
            owner.append((number - 1, j))
    n, nb = len(coords), len(model.bodies)
    rest, d1, d2 = np.zeros((nb, 4, 4)), np.zeros((nb, n, 4, 4)), np.zeros((nb, n, n, 4, 4))
    names = [b.name for b in model.bodies]
    for i, body in enumerate(model.bodies):
        p = -1 if body.parent == GROUND else names.index(body.parent)
        a_p = np.eye(4) if p < 0 else rest[p]
        d1_p = np.zeros((n, 4, 4)) if p < 0 else d1[p]
        d2_p = np.zeros((n, n, 4, 4)) if p < 0 else d2[p]
        parent_origin = np.zeros(3) if p < 0 else np.asarray(model.bodies[p].origin_m)
        local = joint_transform(body, parent_origin, np.zeros(6))
        dlocal = np.zeros((n, 4, 4))
        for k, (b, j) in enumerate(owner):
            if b == i:
                dlocal[k] = _joint_derivatives(body)[j]
        rest[i] = a_p @ local
        d1[i] = d1_p @ local + a_p @ dlocal
        cross = np.einsum("jab,kbc->jkac", d1_p, dlocal)
        d2[i] = d2_p @ local + cross + cross.transpose(1, 0, 2, 3)
    return Chain(tuple(coords), rest, d1, d2, tuple(names))


def body_transforms(model: Model, q: np.ndarray) -> np.ndarray:
    """Evaluate every body's transform ``A_i^0(q)`` (eqs. 2-6), shape (n_bodies, 4, 4).

    Parameters
    ----------
    model : Model
        The model (its bodies and joints).
    q : ndarray, shape (n,)
        Generalized coordinates [m, rad].
    """
    q = np.asarray(q, dtype=float)
    out, names, start = [], [b.name for b in model.bodies], 0
    for number, body in enumerate(model.bodies, start=1):
        count = len(joint_coordinates(body, number))
        p = -1 if body.parent == GROUND else names.index(body.parent)
        parent = np.eye(4) if p < 0 else out[p]
        parent_origin = np.zeros(3) if p < 0 else np.asarray(model.bodies[p].origin_m)
        out.append(parent @ joint_transform(body, parent_origin, q[start:start + count]))
        start += count
    return np.array(out)


def point_jacobian(chain: Chain, body: str, point_m: np.ndarray) -> np.ndarray:
    """Jacobian of a body point's position, ``dR/dq`` at rest, shape (3, n) [m per unit q].

    Parameters
    ----------
    chain : Chain
    body : str
        Body name; ``"ground"`` gives zeros.
    point_m : ndarray, shape (3,)
        The material point's position in the reference frame at rest [m].
    """
    i = chain.index(body)
    if i < 0:
        return np.zeros((3, len(chain.coordinates)))
    local = np.linalg.solve(chain.rest[i], np.append(np.asarray(point_m, float), 1.0))
    return np.einsum("kab,b->ak", chain.d1[i], local)[:3]


def point_hessian(chain: Chain, body: str, point_m: np.ndarray) -> np.ndarray:
    """Second derivatives of a body point's position at rest, shape (3, n, n) [m]."""
    i = chain.index(body)
    n = len(chain.coordinates)
    if i < 0:
        return np.zeros((3, n, n))
    local = np.linalg.solve(chain.rest[i], np.append(np.asarray(point_m, float), 1.0))
    return np.einsum("jkab,b->ajk", chain.d2[i], local)[:3]


def angular_jacobian(chain: Chain, body: str) -> np.ndarray:
    """Jacobian of a body's angular velocity in its own axes at rest (eqs. 11-13), (3, n)."""
    i = chain.index(body)
    rot = chain.rest[i, :3, :3]
    omega = np.einsum("ba,kbc->kac", rot, chain.d1[i, :, :3, :3])
    return np.stack([omega[:, 2, 1], omega[:, 0, 2], omega[:, 1, 0]])
