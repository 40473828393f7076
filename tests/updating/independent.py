"""An independent model of the hopper, written here from the paper's equations, to make
"measured" FRFs with model-form error that ``hopperid.model`` does not share.

Nukeshev et al. (the hopper paper): the hopper (body 1) moves freely in small motions
``u = (x1, y1, z1)``, ``theta = (theta_x1, theta_y1, theta_z1)``; the rod (body 2) slides
along the hopper's x axis (``x2``), so ``q = [x1, y1, z1, theta_x1, theta_y1, theta_z1,
x2]``. A material point ``p`` of the hopper moves by ``u + theta x p``, one of the rod by
``u + theta x p + x2 e_x``. The kinetic energy (the paper's eq. 14) sums, per body,
``m |v_c|^2 / 2 + theta'^T J theta' / 2`` (the rod turns with the hopper); the potential of
the four supports and the rod spring (eq. 16) sums ``delta^T K delta / 2`` of each
element's deformation ``delta`` at its point, and the dissipation (eq. 18) the same with
the dampers. The weights' second-order potential is left out: on this rig it changes
the matrices by less than 1e-3 relative (a coupling of order ``m g |z_c|`` against support
stiffnesses of ``1e4-1e5``), well inside the tolerances the tests ask for.

An accelerometer reads specific force in the body's axes, ``R^T (a - g)`` with
``g = (0, 0, -9.81)``: to first order ``a - g (theta x e_z)``, so a tilt adds
``-g theta_y`` to its x axis and ``+g theta_x`` to its y axis.

Geometry and Table 1 values are read from the bundled model file with ``tomllib`` alone
(not through ``hopperid.model``); a load, a heavier rod, a shifted mass centre and a panel
resonance under one sensor axis are the model-form errors the tests add.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MODEL_FILE = Path(__file__).resolve().parents[2] / "data" / "models" / "scaled_hopper.toml"
G = 9.81
E_X, E_Z = np.eye(3)[0], np.eye(3)[2]


def skew(p) -> np.ndarray:
    """``[p]x``: ``skew(p) @ v = p x v``."""
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def point_map(p, on_rod: bool = False) -> np.ndarray:
    """Displacement of a material point at ``p`` (3 x 7): ``u + theta x p (+ x2 e_x)``."""
    a = np.zeros((3, 7))
    a[:, :3] = np.eye(3)
    a[:, 3:6] = -skew(p)            # theta x p = -p x theta
    if on_rod:
        a[:, 6] = E_X
    return a


def inertia_tensor(j: dict) -> np.ndarray:
    """The paper's tensor from ``xx, yy, zz, xy, xz, yz`` (products ``∫ x y dm``)."""
    xx, yy, zz = j["xx"], j["yy"], j["zz"]
    xy, xz, yz = j.get("xy", 0.0), j.get("xz", 0.0), j.get("yz", 0.0)
    return np.array([[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]])


def rigid_mass(m: float, centre, inertia: np.ndarray, on_rod: bool = False) -> np.ndarray:
    """A rigid body's mass matrix in ``q`` (7 x 7)."""
    g = point_map(centre, on_rod)
    e = np.zeros((3, 7))
    e[:, 3:6] = np.eye(3)
    return m * g.T @ g + e.T @ inertia @ e


@dataclass(frozen=True)
class Truth:
    """The true rig: Table 1 with the changes a test asks for.

    Attributes
    ----------
    stiffness, damping : dict
        Per support axis ``"c_x"`` ... [N/m], ``"b_x"`` ... [N s/m] (all four alike), and
        ``"rod.c"``, ``"rod.b"``.
    rod_mass_factor : float
        The true rod mass over Table 1's.
    loads : tuple of (mass [kg], centre [m], inertia per kg [m^2] (3 x 3))
        Bodies fixed in the hopper that the model may lack.
    hopper_centre_m : (3,) float
        The hopper's true mass centre [m] (Table 1: the origin).
    support_scale : dict
        Support name -> factor on its stiffness (one support unlike the others).
    """

    stiffness: dict
    damping: dict
    rod_mass_factor: float = 1.0
    loads: tuple = ()
    hopper_centre_m: tuple = (0.0, 0.0, 0.0)
    support_scale: dict = field(default_factory=dict)


def _table() -> dict:
    return tomllib.loads(MODEL_FILE.read_text())


def matrices(truth: Truth) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M, B, C`` (7 x 7) of the true rig (module docstring)."""
    raw = _table()
    hopper, rod = raw["body"][0], raw["body"][1]
    m = rigid_mass(hopper["mass_kg"], truth.hopper_centre_m,
                   inertia_tensor(hopper["inertia_kg_m2"]))
    m += rigid_mass(rod["mass_kg"] * truth.rod_mass_factor, rod["mass_centre_m"],
                    inertia_tensor(rod["inertia_kg_m2"]) * truth.rod_mass_factor, on_rod=True)
    for mass, centre, per_kg in truth.loads:
        m += rigid_mass(mass, centre, mass * np.asarray(per_kg))
    c, b = np.zeros((7, 7)), np.zeros((7, 7))
    for element in raw["element"]:
        if element["name"] == "rod":
            c[6, 6] += truth.stiffness["rod.c"]
            b[6, 6] += truth.damping["rod.b"]
            continue
        a = point_map(element["point_m"])
        k = np.diag([truth.stiffness[f"c_{ax}"] for ax in "xyz"])
        d = np.diag([truth.damping[f"b_{ax}"] for ax in "xyz"])
        scale = truth.support_scale.get(element["name"], 1.0)
        c += scale * a.T @ k @ a
        b += a.T @ d @ a
    return m, b, c


def accelerometer_rows(position, on_rod: bool) -> tuple[np.ndarray, np.ndarray]:
    """Displacement rows ``D`` (3 x 7) and tilt rows ``T`` (3 x 7) of a triaxial sensor."""
    d = point_map(position, on_rod)
    t = np.zeros((3, 7))
    t[0, 4] = -G     # x reads -g theta_y
    t[1, 3] = G      # y reads +g theta_x
    return d, t


def magnet_force() -> np.ndarray:
    """Generalized force of 1 N of the magnet between rod and hopper along x: on ``x2``."""
    q = np.zeros(7)
    q[6] = 1.0
    return q


def point_force(point, direction) -> np.ndarray:
    """Generalized force of 1 N along ``direction`` at a hopper point."""
    return point_map(point).T @ np.asarray(direction, float)


def frf(truth: Truth, frequency_hz: np.ndarray, force: np.ndarray,
        sensors: list[tuple[tuple, bool]]) -> np.ndarray:
    """Specific-force FRFs ``H[channel, 0, f]`` [m/s^2 per N] of the sensors (x, y, z each)."""
    m, b, c = matrices(truth)
    s = 2j * np.pi * np.asarray(frequency_hz)
    hq = np.linalg.solve(c[None] + s[:, None, None] * b[None] + (s ** 2)[:, None, None] * m[None],
                         np.broadcast_to(force, (len(s), 7))[..., None])[..., 0]   # (f, 7)
    rows = [accelerometer_rows(p, r) for p, r in sensors]
    d = np.concatenate([r[0] for r in rows])
    t = np.concatenate([r[1] for r in rows])
    h = (s ** 2)[:, None] * (hq @ d.T) + hq @ t.T          # (f, channels)
    return h.T[:, None, :]


def panel(frequency_hz: np.ndarray, fn_hz: float, zeta: float) -> np.ndarray:
    """A base-excited SDOF under a sensor axis: ``(2 zeta w s + w^2) / (s^2 + 2 zeta w s + w^2)``."""
    s = 2j * np.pi * np.asarray(frequency_hz)
    w = 2 * np.pi * fn_hz
    return (2 * zeta * w * s + w * w) / (s * s + 2 * zeta * w * s + w * w)
