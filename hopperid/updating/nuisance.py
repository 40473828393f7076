"""The measurement-error model of an update: per-channel gain and per-sensor delay.

A channel reads ``g_c exp(-i omega tau_s) H_c`` where ``H_c`` is the model's FRF at its
(declared) position, ``g_c = exp(a_c)`` the channel's true over its declared sensitivity
and ``tau_s`` the DAQ delay of its sensor relative to the force channels. The nuisance
parameters ``a_c`` (log gain, a fraction) and ``tau_s`` (in ms, so that both are of order
0.01-1) are estimated with the structural ones under Gaussian priors from the setup file's
tolerances (``sensitivity_tolerance``, ``delay_tolerance_s``): ``a_c ~ N(0, tol)``,
``tau_s ~ N(0, tol)``, and within :data:`CALIBRATION_REACH` tolerances
(:func:`calibration_bounds`): a sensor further off is a fault found by its residuals, not a
fitted gain. A channel is named by ``"<sensor>.<axis>"``; its sensor is the part
before the last dot, so channels of one sensor share a delay across tests.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.ingest.setup import DEFAULT_TOLERANCES

#: Default tolerances, the setup file's (2 % sensitivity: a calibrated accelerometer's;
#: 0.5 ms delay), so that an update without a setup assumes what a setup would.
DEFAULT_SENSITIVITY_TOLERANCE = DEFAULT_TOLERANCES["sensitivity_tolerance"]
DEFAULT_DELAY_TOLERANCE_S = DEFAULT_TOLERANCES["delay_tolerance_s"]
#: Delays are carried in ms.
DELAY_UNIT_S = 1e-3


@dataclass(frozen=True)
class Tolerance:
    """Declared tolerances of one sensor.

    Attributes
    ----------
    sensitivity : float
        1-sigma relative sensitivity error of each of its channels.
    delay_s : float
        1-sigma DAQ delay relative to the force channels [s].
    """

    sensitivity: float = DEFAULT_SENSITIVITY_TOLERANCE
    delay_s: float = DEFAULT_DELAY_TOLERANCE_S


@dataclass(frozen=True)
class NuisanceLayout:
    """Where the nuisance parameters sit and which channels they act on.

    Attributes
    ----------
    channels : tuple of str
        Every channel over the tests (one log gain each).
    sensors : tuple of str
        Every sensor (one delay each).
    channel_index : tuple of ndarray
        Per test: the global index of each of its channels.
    sensor_index : tuple of ndarray
        Per test: the global sensor index of each of its channels.
    gain_std, delay_std : ndarray
        Prior std of each log gain and each delay [ms].
    """

    channels: tuple[str, ...]
    sensors: tuple[str, ...]
    channel_index: tuple[np.ndarray, ...]
    sensor_index: tuple[np.ndarray, ...]
    gain_std: np.ndarray
    delay_std: np.ndarray

    @property
    def size(self) -> int:
        """Number of nuisance parameters."""
        return len(self.channels) + len(self.sensors)

    def names(self) -> tuple[str, ...]:
        """``gain.<channel>`` then ``delay_ms.<sensor>``."""
        return (tuple(f"gain.{c}" for c in self.channels)
                + tuple(f"delay_ms.{s}" for s in self.sensors))


def sensor_of(channel: str) -> str:
    """``"s3.z"`` -> ``"s3"``."""
    return channel.rsplit(".", 1)[0]


def layout(channel_names: Sequence[Sequence[str]],
           tolerances: Mapping[str, Tolerance] | None = None) -> NuisanceLayout:
    """The nuisance layout of tests with these channel names (per test).

    ``tolerances`` maps sensor names to their :class:`Tolerance` (default for others).
    """
    tolerances = tolerances or {}
    channels = tuple(dict.fromkeys(c for names in channel_names for c in names))
    sensors = tuple(dict.fromkeys(sensor_of(c) for c in channels))
    cidx = tuple(np.array([channels.index(c) for c in names], int) for names in channel_names)
    sidx = tuple(np.array([sensors.index(sensor_of(c)) for c in names], int)
                 for names in channel_names)
    tol = [tolerances.get(s, Tolerance()) for s in sensors]
    gain = np.array([tolerances.get(sensor_of(c), Tolerance()).sensitivity for c in channels])
    delay = np.array([t.delay_s for t in tol]) / DELAY_UNIT_S
    return NuisanceLayout(channels, sensors, cidx, sidx, gain, delay)


def factor(lay: NuisanceLayout, test: int, omega: np.ndarray,
           nuisance: np.ndarray) -> np.ndarray:
    """``g_c exp(-i omega tau_s)`` of each line and channel of test ``test``, (n_f, n_ch)."""
    n_c = len(lay.channels)
    a = nuisance[:n_c][lay.channel_index[test]]
    tau = nuisance[n_c:][lay.sensor_index[test]] * DELAY_UNIT_S
    return np.exp(a[None, :] - 1j * omega[:, None] * tau[None, :])


def jacobian_parts(lay: NuisanceLayout, test: int, omega: np.ndarray, h: np.ndarray
                   ) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The two non-zero nuisance columns of each channel's rows and their entries.

    Parameters
    ----------
    lay : NuisanceLayout
    test : int
        The test's index.
    omega : ndarray, shape (n_f,)
        Lines [rad/s].
    h : ndarray, shape (n_f, n_ch, n_in)
        The (already scaled and weighted) prediction.

    Returns
    -------
    ((gain columns, dH/d ln g), (delay columns, dH/d tau))
        Column per channel (shape (n_ch,)) and the complex entries (shape of ``h``).
    """
    delay = -1j * DELAY_UNIT_S * omega[:, None, None] * h
    return ((lay.channel_index[test], h), (len(lay.channels) + lay.sensor_index[test], delay))


def fill_jacobian(lay: NuisanceLayout, test: int, omega: np.ndarray, h: np.ndarray,
                  out: np.ndarray) -> None:
    """Write ``dH/d(nuisance)`` of the (already scaled and weighted) prediction
    ``h[f, ch, in]`` into the zero-filled ``out[part, f, ch, in, k]`` (part 0 real, 1
    imaginary): each channel has two non-zero columns, its gain and its sensor's delay
    (:func:`jacobian_parts`)."""
    rows = np.arange(h.shape[1])
    for col, z in jacobian_parts(lay, test, omega, h):
        out[:, :, rows, :, col] = np.moveaxis(np.stack([z.real, z.imag]), 2, 0)


#: A gain or delay is fitted within this many of its tolerances: a calibrated sensor
#: is not further off. A channel beyond it is a sensor fault (a wrong sensitivity, a sign)
#: found by its residuals (:mod:`hopperid.updating.reconcile`), or the model's error.
CALIBRATION_REACH = 3.0


def calibration_bounds(lay: NuisanceLayout) -> np.ndarray:
    """The largest ``|log gain|`` and ``|delay|`` [ms] of each nuisance parameter:
    :data:`CALIBRATION_REACH` tolerances. Unbounded, the gains absorb what the model
    cannot explain (a heavier rod read as a rod sensor reading low)."""
    return CALIBRATION_REACH * np.concatenate([lay.gain_std, lay.delay_std])


def prior_rows(lay: NuisanceLayout, nuisance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Prior residuals ``x / std`` of the nuisance parameters and their Jacobian."""
    std = np.concatenate([lay.gain_std, lay.delay_std])
    return nuisance / std, np.diag(1.0 / std)
