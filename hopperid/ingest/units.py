"""Units accepted in JSON and table logs, and the explicit conversions to SI.

A channel named like a ROS field has an expected SI unit (``linear_acceleration.*``:
m/s^2, ``angular_velocity.*``: rad/s, ``wrench.force.*``: N, ``wrench.torque.*``: N m).
A unit from :data:`CONVERSIONS` is converted to SI and the conversion recorded in the
history; any other unit not in :data:`SI_UNITS` is an error naming file, topic and channel.
"""

from __future__ import annotations

import math

import numpy as np

from hopperid.errors import LogFormatError

#: Units kept as they are ("" and "1": dimensionless or unknown).
SI_UNITS = frozenset({"m/s^2", "rad/s", "N", "N m", "m", "m/s", "rad", "s", "kg", "V", "A", "Pa", "Hz", "1", ""})
#: unit -> (SI unit, factor): value_SI = factor * value.
CONVERSIONS: dict[str, tuple[str, float]] = {
    "g": ("m/s^2", 9.80665),  # standard gravity, exact by definition
    "mm/s^2": ("m/s^2", 1e-3),
    "deg/s": ("rad/s", math.pi / 180.0),
    "mN": ("N", 1e-3),
    "kN": ("N", 1e3),
    "N mm": ("N m", 1e-3),
    "mm": ("m", 1e-3),
    "mV": ("V", 1e-3),
}
_EXPECTED = {"linear_acceleration.": "m/s^2", "angular_velocity.": "rad/s", "wrench.force.": "N", "wrench.torque.": "N m"}


def expected_unit(channel: str) -> str | None:
    """The SI unit a ROS-named channel must have, or None for other names."""
    return next((u for prefix, u in _EXPECTED.items() if channel.startswith(prefix)), None)


def to_si(values: np.ndarray, channel: str, unit: str, where: str) -> tuple[np.ndarray, str, str]:
    """Convert one channel to its SI unit.

    Parameters
    ----------
    values : ndarray, shape (samples,)
    channel, unit : str
    where : str
        ``"file, topic"`` for the error message.

    Returns
    -------
    values : ndarray
        Converted (the input itself when no conversion is needed).
    unit : str
        The SI unit.
    note : str
        What was converted, for the history ("" when nothing was).

    Raises
    ------
    LogFormatError
        Unknown unit, or a unit that does not fit the channel.
    """
    want = expected_unit(channel)
    if unit in CONVERSIONS:
        si, factor = CONVERSIONS[unit]
        if want is not None and si != want:
            raise LogFormatError(f"{where}: channel {channel}: unit {unit!r} is not a unit of {want}")
        return values * factor, si, f"converted {channel} from {unit} to {si} (x {factor!r})"
    if unit not in SI_UNITS or (want is not None and unit != want):
        hint = f"expected {want!r}" if want else f"known: {', '.join(sorted(SI_UNITS | set(CONVERSIONS)))}"
        raise LogFormatError(f"{where}: channel {channel}: unknown or wrong unit {unit!r} ({hint})")
    return values, unit, ""
