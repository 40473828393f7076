"""Free parameters of a model update: names, bounds, priors and their validation.

A free parameter is a model parameter addressed by name (see
:mod:`hopperid.model.parameters`: ``support.c_x``, ``support.3.c_z``, ``rod.b``,
``hopper.m`` ...). The updating works on ``theta = ln p``, so every free parameter must
start positive and stay inside positive bounds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import ParameterError
from hopperid.model.parameters import get_parameter, resolve
from hopperid.model.spec import Model

#: Default bounds: the starting value divided / multiplied by this factor.
DEFAULT_BOUND_FACTOR = 10.0


@dataclass(frozen=True)
class FreeParameter:
    """One free parameter of an update.

    Attributes
    ----------
    name : str
        Model parameter name (``support.c_x``, ``support.3.c_z``, ``rod.b`` ...).
    initial : float
        Starting (nominal) value [SI unit of the parameter].
    lower, upper : float
        Bounds [same unit], ``0 < lower < initial < upper``.
    prior_mean, prior_std : float or None
        Gaussian prior on the value [same unit]; ``None`` for no prior. It enters the
        least squares as ``(ln p - ln prior_mean) / (prior_std / prior_mean)``.
    """

    name: str
    initial: float
    lower: float
    upper: float
    prior_mean: float | None = None
    prior_std: float | None = None


def _spec(entry: str | Mapping, index: int) -> dict:
    if isinstance(entry, str):
        return {"name": entry}
    if not isinstance(entry, Mapping) or "name" not in entry:
        raise ParameterError(f"free parameter {index}: expected a name or a mapping with "
                             f"'name', got {entry!r}")
    unknown = set(entry) - {"name", "lower", "upper", "prior_mean", "prior_std"}
    if unknown:
        raise ParameterError(f"free parameter {entry['name']!r}: unknown key(s) "
                             f"{', '.join(sorted(unknown))}; valid: name, lower, upper, "
                             "prior_mean, prior_std")
    return dict(entry)


def _free_parameter(model: Model, spec: dict) -> FreeParameter:
    name = spec["name"]
    start = get_parameter(model, name)          # ParameterError lists the valid names
    if not start > 0.0:
        raise ParameterError(f"free parameter {name!r} starts at {start:g}: the update works "
                             "on ln p and needs a positive starting value")
    lower = float(spec.get("lower", start / DEFAULT_BOUND_FACTOR))
    upper = float(spec.get("upper", start * DEFAULT_BOUND_FACTOR))
    if not 0.0 < lower < start < upper:
        raise ParameterError(f"free parameter {name!r}: bounds [{lower:g}, {upper:g}] must "
                             f"be positive and hold the starting value {start:g} strictly "
                             "inside")
    mean, std = spec.get("prior_mean"), spec.get("prior_std")
    if (mean is None) != (std is None):
        raise ParameterError(f"free parameter {name!r}: give both prior_mean and prior_std")
    if mean is not None and not (float(mean) > 0.0 and float(std) > 0.0):
        raise ParameterError(f"free parameter {name!r}: prior_mean={mean} and "
                             f"prior_std={std} must be positive")
    return FreeParameter(name, start, lower, upper,
                         None if mean is None else float(mean),
                         None if std is None else float(std))


def _check_overlap(model: Model, names: Sequence[str]) -> None:
    owners: dict[tuple, str] = {}
    for name in names:
        for target in resolve(model, name):
            key = (target.kind, target.index, target.attr, target.axis)
            if key in owners:
                first = owners[key]
                what = "is listed twice" if first == name else f"overlaps {first!r}"
                where = (model.elements[target.index].name if target.kind == "element"
                         else model.bodies[target.index].name)
                raise ParameterError(f"free parameter {name!r} {what}: both set {where} "
                                     f"{target.attr}; free the group or its members, not "
                                     "both")
            owners[key] = name


def free_parameters(model: Model, entries: Sequence[str | Mapping]) -> tuple[FreeParameter, ...]:
    """Validate and resolve the free parameters of an update.

    Parameters
    ----------
    model : Model
        The starting (nominal) model.
    entries : sequence of str or mapping
        Parameter names, or mappings with ``name`` and optional ``lower``, ``upper``,
        ``prior_mean``, ``prior_std`` [SI units of the parameter].

    Raises
    ------
    ParameterError
        Unknown name (the message lists the valid names), a non-positive start, bounds that
        exclude the start, an incomplete prior, or a parameter listed twice or overlapping
        another (``support.c_z`` with ``support.3.c_z``).
    """
    if len(entries) == 0:
        raise ParameterError("no free parameters given")
    specs = [_spec(e, i) for i, e in enumerate(entries)]
    params = tuple(_free_parameter(model, s) for s in specs)
    _check_overlap(model, [p.name for p in params])
    return params


def log_bounds(params: Sequence[FreeParameter]) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of ``theta = ln p``, each of shape (n_p,)."""
    return (np.log([p.lower for p in params]), np.log([p.upper for p in params]))
