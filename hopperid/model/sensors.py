"""What a body-mounted accelerometer measures, to first order in the motion.

An accelerometer measures specific force in its own (body-fixed) axes,
``f = R^T (a - g_vec)`` with ``g_vec = (0, 0, -g)``. To first order in the small rotation
``theta`` of the body carrying it, ``f = a + g e_z - g theta x e_z``, i.e.

``f_x = a_x - g theta_y``, ``f_y = a_y + g theta_x``, ``f_z = a_z + g``:

the rest value ``+g`` on an upright z axis plus the gravity projection under small
rotations. The same map serves the virtual rig (time domain) and FRF predictions
(frequency domain), so measurement and model see one sensor model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.model.kinematics import Chain, angular_jacobian
from hopperid.model.lagrange import LinearModel
from hopperid.model.response import ModalDecomposition, frf, point_outputs, signed_axis
from hopperid.model.spec import AXES


@dataclass(frozen=True)
class AccelerometerMap:
    """Linear maps from the generalized coordinates to accelerometer channels.

    Attributes
    ----------
    displacement : ndarray, shape (n_channels, n)
        Point displacement along each sensor axis per unit q; acceleration is this times q''.
    tilt : ndarray, shape (n_channels, n)
        Gravity projection per unit q [m/s^2 per m or rad].
    rest_m_s2 : ndarray, shape (n_channels,)
        Reading at rest [m/s^2] (``+g`` on an upright z axis).
    """

    displacement: np.ndarray
    tilt: np.ndarray
    rest_m_s2: np.ndarray


def accelerometer_map(chain: Chain, body: str, position_m: Sequence[float],
                      axes: Sequence[str] = AXES, gravity_m_s2: float = 9.81) -> AccelerometerMap:
    """Return the accelerometer map of a sensor on ``body`` at ``position_m``.

    Parameters
    ----------
    chain : Chain
    body : str
    position_m : sequence of 3 float
        Sensor position in the reference frame at rest [m].
    axes : sequence of str
        Sensor axes as reference axes, ``"-y"`` for a flipped one.
    gravity_m_s2 : float
        Gravitational acceleration [m/s^2]; 0 leaves out the gravity projection.
    """
    theta = angular_jacobian(chain, body)
    g = gravity_m_s2
    per_axis = np.array([-g * theta[1], g * theta[0], np.zeros(theta.shape[1])])
    tilt, rest = [], []
    for axis in axes:
        sign, k = signed_axis(axis)
        tilt.append(sign * per_axis[k])
        rest.append(sign * g if k == 2 else 0.0)
    return AccelerometerMap(point_outputs(chain, body, position_m, axes), np.array(tilt),
                            np.array(rest))


def stack_maps(maps: Sequence[AccelerometerMap]) -> AccelerometerMap:
    """Concatenate the channels of several sensors."""
    return AccelerometerMap(np.vstack([m.displacement for m in maps]),
                            np.vstack([m.tilt for m in maps]),
                            np.concatenate([m.rest_m_s2 for m in maps]))


def specific_force_frf(lm: LinearModel, frequency_hz: np.ndarray, inputs: np.ndarray,
                       sensors: AccelerometerMap,
                       decomposition: ModalDecomposition | None = None) -> np.ndarray:
    """FRFs from inputs to accelerometer readings [m/s^2 per N], ``H[channel, input, f]``.

    ``H = (-omega^2 D + T) H_q`` with ``D`` the displacement map, ``T`` the tilt map and
    ``H_q`` the receptance of the generalized coordinates.
    """
    omega = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    hq = frf(lm, frequency_hz, inputs, decomposition=decomposition)   # (n, n_in, f)
    accel = np.einsum("cn,nif->cif", sensors.displacement, hq) * -(omega ** 2)
    return accel + np.einsum("cn,nif->cif", sensors.tilt, hq)


def specific_force(sensors: AccelerometerMap, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Accelerometer readings from a time response, shape (n_channels, n_t) [m/s^2]."""
    return sensors.displacement @ qdd + sensors.tilt @ q + sensors.rest_m_s2[:, None]
