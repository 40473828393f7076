"""The design problem: criteria, the varied parameters and the modes with their gradients.

Criteria: the one criterion of every output (:mod:`hopperid.model.criterion`,
docs/criterion.md) -- every mode at ``f <= LO (1 - R)`` or ``f >= HI (1 + R)`` and settling
to 5 % within ``T`` (``zeta 2 pi f >= ln 20 / T``) -- with a stated margin off each limit.

M, B and C are linear in stiffness, damping and inertia parameters, so a design point is
``X(v) = X0 + sum_i (v_i - v0_i) dX_i`` with the exact derivatives of
:func:`hopperid.model.parameter_derivative`; mode gradients follow by eigenvalue
perturbation of the quadratic eigenproblem (M, B, C symmetric, so left = right vectors):
``d lambda = -phi^T (lambda^2 dM + lambda dB + dC) phi / phi^T (2 lambda M + B) phi``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import DesignError
from hopperid.model import Model, assemble, build_basis, get_parameter, parameter_derivative, \
    parameter_names, set_parameters
from hopperid.model.conditions import check_names
from hopperid.model.criterion import Criterion, clearance_slack, settle_slack
from hopperid.model.poles import Derivatives, ModeSet, derivatives_of, mode_set, split_modes

#: The six shared support parameters varied by default.
DEFAULT_VARY = ("support.c_x", "support.c_y", "support.c_z",
                "support.b_x", "support.b_y", "support.b_z")
#: Default bounds as factors of the model value: stiffness, damping (and anything else).
STIFFNESS_FACTORS = (0.5, 2.0)
DAMPING_FACTORS = (0.25, 4.0)
OTHER_FACTORS = (0.5, 2.0)
#: The stated margin a proposal keeps off every limit by default (``--margin``) [-].
DEFAULT_MARGIN = 0.02


@dataclass(frozen=True)
class Criteria:
    """What the design must meet: the one criterion (:mod:`hopperid.model.criterion`) at
    every operating condition, with a margin off each limit.

    Attributes
    ----------
    band_hz : (float, float)
        Operating band of the electromagnet ``(LO, HI)`` [Hz].
    clearance : float
        Required separation ``R`` as a fraction of the nearest band edge [-].
    settle_s : float or None
        Settling time ``T`` [s] (None: no settling requirement).
    margin : float
        Extra margin in log units by which a robust design tightens every limit [-].
    limit_margin : float
        The stated margin the proposal keeps off every limit, as a fraction: each slack of
        :func:`~hopperid.model.criterion.condition_slacks` must be ``>= log(1 + limit_margin)``
        (frequencies ``limit_margin`` further from their limits, decay rates that much
        faster) [-]. Default 2 %.
    """

    band_hz: tuple[float, float]
    clearance: float
    settle_s: float | None = None
    margin: float = 0.0
    limit_margin: float = DEFAULT_MARGIN

    def __post_init__(self) -> None:
        lo, hi = self.band_hz
        if not all(np.isfinite([lo, hi, self.clearance, self.margin, self.limit_margin])):
            raise DesignError(f"--operating-hz {lo},{hi}, --clearance {self.clearance} and "
                              f"--margin {self.limit_margin} must be finite")
        if not 0 < lo <= hi:
            raise DesignError(f"--operating-hz {lo:g},{hi:g}: need 0 < LO <= HI")
        if not 0 <= self.clearance < 1:
            raise DesignError(f"--clearance {self.clearance:g} must be in [0, 1)")
        if self.settle_s is not None and not self.settle_s > 0:
            raise DesignError(f"--settle-s {self.settle_s:g} must be > 0")
        if not 0 <= self.limit_margin < 0.5:
            raise DesignError(f"--margin {self.limit_margin:g} must be in [0, 0.5)")

    @property
    def criterion(self) -> Criterion:
        """The shared criterion, without margins (what "clear" and "settles" mean)."""
        return Criterion(self.band_hz, self.clearance, self.settle_s)

    @property
    def tightening(self) -> float:
        """Every slack must be at least this [log units]: ``log(1 + limit_margin) + margin``."""
        return float(np.log1p(self.limit_margin) + self.margin)

    @property
    def below_hz(self) -> float:
        """Highest frequency allowed below the band, ``LO (1 - R)`` tightened [Hz]."""
        return self.criterion.below_hz * np.exp(-self.tightening)

    @property
    def above_hz(self) -> float:
        """Lowest frequency allowed above the band, ``HI (1 + R)`` tightened [Hz]."""
        return self.criterion.above_hz * np.exp(self.tightening)

    @property
    def decay_rate(self) -> float:
        """Required ``zeta omega = -Re(lambda)`` [1/s], tightened (0 without a settling time)."""
        return self.criterion.decay_rate_1_s * float(np.exp(self.tightening))


@dataclass(frozen=True)
class Space:
    """The varied parameters and the linear pieces of M, B and C they move.

    Attributes
    ----------
    names : tuple of str
        Parameter names (as ``update --free``).
    initial : ndarray, shape (p,)
        The model's values [SI].
    lower, upper : ndarray, shape (p,)
        Bounds [SI].
    M0, B0, C0 : ndarray, shape (n, n)
        The model's matrices.
    dM, dB, dC : ndarray, shape (p, n, n)
        Exact derivatives per unit of each parameter.
    coordinates : tuple of str
    condition : tuple of (str, float)
        The operating condition (``--across`` parameter values) of these matrices; () for
        the model's own.
    """

    names: tuple[str, ...]
    initial: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    M0: np.ndarray
    B0: np.ndarray
    C0: np.ndarray
    dM: np.ndarray
    dB: np.ndarray
    dC: np.ndarray
    coordinates: tuple[str, ...]
    condition: tuple[tuple[str, float], ...] = ()

    def matrices(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M, B, C at parameter ``values`` [SI], shape (p,); of a stack of ``k`` points,
        shape (k, p), stacks of shape (k, n, n)."""
        dv = np.asarray(values, float) - self.initial
        return (self.M0 + np.tensordot(dv, self.dM, 1), self.B0 + np.tensordot(dv, self.dB, 1),
                self.C0 + np.tensordot(dv, self.dC, 1))


@dataclass(frozen=True)
class Stack:
    """The spaces of every operating condition with their matrices stacked, so that the
    modes of all conditions are one stacked eigenproblem (:func:`modes_over`).

    Attributes
    ----------
    spaces : tuple of Space
        One per condition (same names, values and bounds).
    base : ndarray, shape (k, 3, n, n)
        M0, B0 and C0 of each condition.
    slopes : ndarray, shape (p, k * 3 * n * n)
        dM, dB and dC of each condition per unit of each parameter, flattened.
    derivatives : Derivatives
        dM, dB and dC, each shape (k, p, n, n), as the gradients use them.
    """

    spaces: tuple[Space, ...]
    base: np.ndarray
    slopes: np.ndarray
    derivatives: Derivatives


def stack_spaces(spaces: Sequence[Space]) -> Stack:
    """The :class:`Stack` of one space per operating condition."""
    spaces = tuple(spaces)
    base = np.array([[s.M0, s.B0, s.C0] for s in spaces], float)
    d = tuple(np.array([getattr(s, a) for s in spaces], float) for a in ("dM", "dB", "dC"))
    slopes = np.stack(d, axis=2).transpose(1, 0, 2, 3, 4).reshape(len(spaces[0].names), -1)
    return Stack(spaces, base, slopes, derivatives_of(*d))


def modes_over(stack: Stack, values: np.ndarray, gradients: bool = False) -> ModeSet:
    """Modes (and optionally gradients) at ``values`` [SI], shape (p,), at every condition
    of ``stack``: a :class:`ModeSet` whose arrays have a leading axis of conditions
    (:func:`~hopperid.model.poles.split_modes` gives one per condition); the same numbers
    as :func:`modes_at` of each space."""
    dv = np.asarray(values, float) - stack.spaces[0].initial
    mats = stack.base + np.dot(dv, stack.slopes).reshape(stack.base.shape)
    return mode_set(mats[:, 0], mats[:, 1], mats[:, 2],
                    stack.derivatives if gradients else None)


def modes_each(spaces: Sequence[Space], values: np.ndarray) -> tuple[ModeSet, ...]:
    """The modes at ``values`` [SI] at every condition (:func:`modes_over`), one set each."""
    return split_modes(modes_over(stack_spaces(spaces), values))


def default_bounds(name: str, value: float) -> tuple[float, float]:
    """Default bounds of a parameter [SI]: x0.5-x2 stiffness, x0.25-x4 damping."""
    attr = name.rsplit(".", 1)[-1]
    factors = STIFFNESS_FACTORS if attr.startswith("c") else \
        DAMPING_FACTORS if attr.startswith("b") else OTHER_FACTORS
    return value * factors[0], value * factors[1]


def expand_names(model: Model, names: Sequence[str]) -> tuple[str, ...]:
    """Expand ``HEAD.*`` into every parameter named ``HEAD.<attr>`` (``support.3.*``: the
    six stiffness and damping parameters of support 3; ``support.*``: the shared ones)."""
    out: list[str] = []
    valid = parameter_names(model)
    for name in names:
        if name.endswith(".*"):
            head = name[:-2]
            matched = [n for n in valid if n.rpartition(".")[0] == head]
            if not matched:
                raise DesignError(f"--vary: {name!r} matches no parameter; valid names: "
                                  f"{', '.join(valid)}")
            out += matched
        else:
            out.append(name)
    return tuple(out)


def _check_names(model: Model, names: Sequence[str]) -> None:
    if not names:
        raise DesignError("--vary: no parameter to vary")
    check_names(model, names, "--vary", DesignError)


def _value(model: Model, name: str) -> float:
    """The parameter's value; for a group whose elements differ (a worn support), the
    geometric mean of theirs (the design then sets them all to one value)."""
    from hopperid.model.parameters import resolve

    try:
        targets = resolve(model, name)
        values = np.array([get_parameter(model, name)]) if not _differs(model, name) else \
            np.array([getattr(model.elements[t.index], "stiffness_n_m" if t.attr == "c"
                              else "damping_n_s_m")[t.axis] for t in targets])
    except KeyError as exc:
        raise DesignError(f"--vary: {exc}") from None
    if not np.all(values > 0):
        raise DesignError(f"--vary: parameter {name!r} is {values.min():g}; a design needs "
                          "a positive starting value")
    return float(values[0]) if np.all(values == values[0]) else float(np.exp(np.log(values).mean()))


def _initial(model: Model, names: Sequence[str]) -> tuple[np.ndarray, Model]:
    """Starting values and the model they describe (differing groups set to one value)."""
    values = np.array([_value(model, n) for n in names])
    differ = {n: v for n, v in zip(names, values) if _differs(model, n)}
    return values, set_parameters(model, differ) if differ else model


def _differs(model: Model, name: str) -> bool:
    try:
        get_parameter(model, name)
    except KeyError:
        return True
    return False


def _bounds(names: Sequence[str], initial: np.ndarray,
            bounds: Mapping[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    unknown = [k for k in bounds if k not in names]
    if unknown:
        raise DesignError(f"--bounds: {unknown[0]!r} is not a varied parameter "
                          f"({', '.join(names)})")
    pairs = [bounds.get(n, default_bounds(n, v)) for n, v in zip(names, initial)]
    for name, (lo, hi) in zip(names, pairs):
        if not 0 < lo <= hi:
            raise DesignError(f"--bounds {name}={lo:g}:{hi:g}: need 0 < LO <= HI")
    return np.array([p[0] for p in pairs], float), np.array([p[1] for p in pairs], float)


def _check_overlap(model: Model, names: Sequence[str], space: Space) -> None:
    """Reject names that move the same number twice (e.g. support.c_z and support.3.c_z)."""
    for i, a in enumerate(names):
        for j in range(i + 1, len(names)):
            for da, db in ((space.dB[i], space.dB[j]), (space.dC[i], space.dC[j]),
                           (space.dM[i], space.dM[j])):
                if np.any(da) and np.any(db) and _shares_target(model, a, names[j]):
                    raise DesignError(f"--vary: {a!r} and {names[j]!r} set the same element; "
                                      "vary one of them")


def _shares_target(model: Model, a: str, b: str) -> bool:
    from hopperid.model.parameters import resolve

    return bool(set(resolve(model, a)) & set(resolve(model, b)))


def design_space(model: Model, names: Sequence[str] = DEFAULT_VARY,
                 bounds: Mapping[str, tuple[float, float]] | None = None) -> Space:
    """Build the varied-parameter space of ``model``.

    Parameters
    ----------
    model : Model
    names : sequence of str
        Varied parameters (default the six shared support stiffnesses and dampers);
        ``HEAD.*`` stands for every ``HEAD.<attr>`` (see :func:`expand_names`).
    bounds : mapping of name -> (low, high), optional
        Bounds [SI]; defaults x0.5-x2 for stiffness, x0.25-x4 for damping.

    Notes
    -----
    A group name whose elements hold different values (``support.c_z`` on a model with a
    worn support) starts from their geometric mean: every design point sets all of them to
    one value, as :func:`~hopperid.model.set_parameters` does with that name. The space's
    matrices are those of that evened-out model.

    Raises
    ------
    DesignError
        An unknown, repeated or overlapping name, a non-positive value or a bad bound.
    """
    names = expand_names(model, names)
    _check_names(model, names)
    initial, start = _initial(model, names)
    lower, upper = _bounds(names, initial, dict(bounds or {}))
    basis = build_basis(model)
    lm = assemble(start, basis)
    derivs = [parameter_derivative(model, basis, n) for n in names]
    space = Space(names, initial, lower, upper, lm.M, lm.B, lm.C,
                  np.array([d[0] for d in derivs]), np.array([d[1] for d in derivs]),
                  np.array([d[2] for d in derivs]), lm.coordinates)
    _check_overlap(model, names, space)
    return space


def apply(model: Model, space: Space, values: np.ndarray) -> Model:
    """``model`` with the varied parameters set to ``values`` [SI]."""
    return set_parameters(model, dict(zip(space.names, map(float, values))))


def modes_at(space: Space, values: np.ndarray, gradients: bool = False) -> ModeSet:
    """Modes (and optionally gradients w.r.t. the varied parameters) at ``values`` [SI].

    Parameters
    ----------
    space : Space
        The varied parameters and their model.
    values : ndarray, shape (n_p,)
        Parameter values [SI].
    gradients : bool
        Also the gradients of the modes w.r.t. the parameters.
    """
    m, b, c = space.matrices(values)
    return mode_set(m, b, c, (space.dM, space.dB, space.dC) if gradients else None)


def meets(modes: ModeSet, criteria: Criteria, rtol: float = 0.0) -> tuple[bool, bool]:
    """``(clear, settles)``: whether every mode meets clearance and settling with the
    criteria's margins (every slack ``>= criteria.tightening``).

    ``rtol`` loosens each limit by that fraction (for checking a solver's answer).

    Parameters
    ----------
    modes : ModeSet
        The modes to check.
    criteria : Criteria
        Clearance and settling limits.
    rtol : float
        Fraction by which each limit is loosened [-].
    """
    need = criteria.tightening - np.log1p(rtol)
    c = criteria.criterion
    clear = bool(np.all(clearance_slack(modes.frequency_hz, modes.damping_ratio, c) >= need))
    settles = bool(np.all(settle_slack(modes.frequency_hz, modes.damping_ratio, c) >= need))
    return clear, settles
