"""Operating conditions: the criterion over a range of a parameter (``--across NAME=LO:HI``).

A hopper empties as it runs (``fill.m`` from full to nearly nothing) and every mode moves
with it. A verdict "clear at every condition" is checked on a grid of each ``--across``
range, refined until no mode can cross a limit between grid points unseen:

- the grid starts with :data:`INITIAL_POINTS` evenly spaced values per range;
- every slack ``s(w)`` of the criterion (:func:`hopperid.model.poles.verdict_slacks`, log
  units, modes sorted by frequency) and its exact derivative ``ds/dw`` (eigenvalue
  perturbation) are computed at both ends of each interval ``[a, b]`` and at its midpoint
  ``c``;
- on each half, say ``[a, c]``, a slack with slope at most ``L`` in magnitude stays above
  ``(s(a) + s(c) - L (c - a)) / 2``; ``L`` is :data:`SAFETY_FACTOR` times the largest
  ``|ds/dw|`` seen at ``a``, ``c`` and ``b`` (sorted modes that cross keep their slopes, so
  the bound holds through a crossing);
- the interval is accepted when every slack met at both ends is met at the midpoint and
  that bound is ``>= 0`` on both halves: no mode crosses a limit inside. Otherwise the
  midpoint joins the grid. Intervals narrower than the range / :data:`MIN_DIVISIONS` are
  not split further and are counted as unresolved.

With several ranges the grid is their product and each axis is refined along its lines.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import OptionError
from hopperid.model.criterion import Criterion, Verdict, judge
from hopperid.model.lagrange import assemble, build_basis, parameter_derivative
from hopperid.model.parameters import parameter_names, set_parameters
from hopperid.model.poles import ModeSet, mode_set, verdict_slacks

#: Grid points per range before refinement.
INITIAL_POINTS = 5
#: The slope bound of an interval is this many times the largest slope seen on it.
SAFETY_FACTOR = 1.5
#: Intervals are not split below the range / MIN_DIVISIONS.
MIN_DIVISIONS = 256
#: At most this many refinement passes.
MAX_PASSES = 8

Condition = tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class Across:
    """A parameter's operating range.

    Attributes
    ----------
    name : str
        A parameter name (as ``update --free``), e.g. ``fill.m``.
    low, high : float
        Its range [SI].
    """

    name: str
    low: float
    high: float


def parse_across(text: str) -> Across:
    """``"fill.m=0.5:10"`` -> ``Across("fill.m", 0.5, 10.0)``."""
    name, eq, rng = text.partition("=")
    low, colon, high = rng.partition(":")
    try:
        if not eq or not colon or not name.strip():
            raise ValueError
        out = Across(name.strip(), float(low), float(high))
    except ValueError:
        raise OptionError(f"--across {text!r}: expected NAME=LO:HI, e.g. fill.m=0.5:10") from None
    if not (np.isfinite(out.low) and np.isfinite(out.high) and 0 <= out.low <= out.high):
        raise OptionError(f"--across {text!r}: need 0 <= LO <= HI, finite")
    return out


def check_names(model, names: Sequence[str], option: str,
                error: type[Exception] = OptionError) -> None:
    """Reject unknown or repeated parameter names given to ``option`` (raising ``error``)."""
    valid = parameter_names(model)
    for name in names:
        if name not in valid:
            raise error(f"{option}: unknown parameter {name!r}; valid names: {', '.join(valid)}")
    if len(set(names)) != len(names):
        raise error(f"{option}: a parameter is named twice in {', '.join(names)}")


def check_across(model, across: Sequence[Across]) -> None:
    """Reject unknown or repeated ``--across`` parameter names."""
    check_names(model, [a.name for a in across], "--across")


@dataclass(frozen=True)
class Grid:
    """The refined grid of operating conditions and how it was certified.

    Attributes
    ----------
    across : tuple of Across
    axes : tuple of ndarray
        Grid values of each range [SI], ascending.
    unresolved : int
        Intervals left at the finest width without passing the check.
    passes : int
        Refinement passes made.
    """

    across: tuple[Across, ...]
    axes: tuple[np.ndarray, ...]
    unresolved: int
    passes: int

    @property
    def conditions(self) -> list[Condition]:
        """Every grid point, as ``((name, value), ...)``."""
        return conditions(self.across, self.axes)


def initial_axes(across: Sequence[Across]) -> tuple[np.ndarray, ...]:
    """:data:`INITIAL_POINTS` evenly spaced values per range (one for a point range)."""
    return tuple(np.linspace(a.low, a.high, INITIAL_POINTS) if a.high > a.low
                 else np.array([a.low]) for a in across)


def conditions(across: Sequence[Across], axes: Sequence[np.ndarray]) -> list[Condition]:
    """The product grid as conditions ``((name, value), ...)``."""
    names = [a.name for a in across]
    return [tuple(zip(names, map(float, point))) for point in itertools.product(*axes)]


def modes_at_condition(model, condition: Condition) -> ModeSet:
    """The modes of ``model`` at ``condition``, with gradients w.r.t. its parameters."""
    m = set_parameters(model, dict(condition))
    basis = build_basis(m)
    lm = assemble(m, basis)
    d = [parameter_derivative(m, basis, name) for name, _ in condition]
    return mode_set(lm.M, lm.B, lm.C, tuple(np.array([x[i] for x in d]) for i in range(3)))


Evaluate = Callable[[Condition], tuple[np.ndarray, np.ndarray]]


def slack_evaluator(model, criterion) -> Evaluate:
    """``condition -> (slack, gradient)`` of ``model``'s verdicts (cached)."""
    cache: dict[Condition, tuple[np.ndarray, np.ndarray]] = {}

    def evaluate(condition: Condition) -> tuple[np.ndarray, np.ndarray]:
        if condition not in cache:
            cache[condition] = verdict_slacks(modes_at_condition(model, condition), criterion)
        return cache[condition]
    return evaluate


def interval_ok(a: tuple, b: tuple, mid: tuple, h: float) -> bool:
    """Whether no slack met at both ends can cross zero inside the interval (module doc).

    ``a``, ``b``, ``mid``: ``(slack, d slack / dw)`` at the ends and the midpoint, shapes
    (m,); ``h``: the interval's width [SI]."""
    (sa, ga), (sb, gb), (sm, gm) = a, b, mid
    met = np.isfinite(sa) & np.isfinite(sb) & (sa >= 0) & (sb >= 0)
    if not np.any(met):
        return True
    slope = SAFETY_FACTOR * np.max(np.abs([ga[met], gb[met], gm[met]]), axis=0)
    sa, sb, sm = sa[met], sb[met], np.where(np.isnan(sm[met]), -np.inf, sm[met])
    with np.errstate(invalid="ignore", over="ignore"):
        low = np.minimum(sa, sb) + sm - slope * h / 2
    return bool(np.all(sm >= 0) and np.all(np.where(np.isnan(low), np.inf, low) >= 0))


def _split(axes, d, across, evaluate) -> tuple[set[float], int]:
    """Midpoints to add on axis ``d`` and the intervals too narrow to split."""
    add, stuck = set(), 0
    names = [x.name for x in across]
    width = (across[d].high - across[d].low) / MIN_DIVISIONS
    others = [axes[k] if k != d else [None] for k in range(len(axes))]
    for point in itertools.product(*others):
        for a, b in zip(axes[d][:-1], axes[d][1:]):
            at = [tuple(zip(names, [*point[:d], w, *point[d + 1:]])) for w in (a, b, (a + b) / 2)]
            ok = interval_ok(*[(e[0], e[1][:, d]) for e in map(evaluate, at)], b - a)
            if not ok and b - a > width:
                add.add(float((a + b) / 2))
            elif not ok:
                stuck += 1
    return add, stuck


def refine(across: Sequence[Across], evaluate: Evaluate,
           axes: Sequence[np.ndarray] | None = None) -> Grid:
    """Refine the grid until every interval passes :func:`interval_ok` (module doc).

    Parameters
    ----------
    across : sequence of Across
    evaluate : callable
        ``condition -> (slack, gradient)``, shapes (m,) and (m, len(across)).
    axes : sequence of ndarray, optional
        The grid to start from (default :func:`initial_axes`).
    """
    across = tuple(across)
    axes = [np.asarray(a, float) for a in (axes or initial_axes(across))]
    stuck = passes = 0
    for passes in range(1, MAX_PASSES + 1):
        stuck, grew = 0, False
        for d in range(len(axes)):
            add, s = _split(axes, d, across, evaluate)
            stuck += s
            if add:
                axes[d], grew = np.union1d(axes[d], sorted(add)), True
        if not grew:
            break
    return Grid(across, tuple(axes), stuck, passes)


@dataclass(frozen=True)
class ModeRange:
    """One mode (by frequency order) over the operating conditions.

    Attributes
    ----------
    mode : int
        1-based, in frequency order at each condition.
    frequency_hz : (float, float)
        Lowest and highest natural frequency over the grid [Hz].
    clear, settles : bool
        At every grid condition.
    worst_clearance, worst_settling : Verdict
        The verdict at the condition of the least clearance (settling) slack.
    worst_clearance_at, worst_settling_at : Condition
    """

    mode: int
    frequency_hz: tuple[float, float]
    clear: bool
    settles: bool
    worst_clearance: Verdict
    worst_clearance_at: Condition
    worst_settling: Verdict
    worst_settling_at: Condition


def judge_across(model, criterion: Criterion, across: Sequence[Across]
                 ) -> tuple[Grid, tuple[ModeRange, ...]]:
    """The criterion's verdicts on ``model`` over the operating ranges ``across``, on a
    grid refined as the module docstring says.

    Parameters
    ----------
    model : Model
    criterion : Criterion
    across : sequence of Across

    Returns
    -------
    Grid, tuple of ModeRange
    """
    check_across(model, across)
    grid = refine(across, slack_evaluator(model, criterion))
    verdicts = []
    for cond in grid.conditions:
        m = modes_at_condition(model, cond)
        verdicts.append((cond, judge(m.frequency_hz, m.damping_ratio, criterion)))
    out = []
    for k in range(len(verdicts[0][1])):
        rows = [(c, v[k]) for c, v in verdicts]
        f = [v.frequency_hz for _, v in rows]
        wc = min(rows, key=lambda r: r[1].clearance_slack)
        ws = min(rows, key=lambda r: r[1].settle_slack)
        out.append(ModeRange(k + 1, (min(f), max(f)), all(v.clear for _, v in rows),
                             all(v.settles for _, v in rows), wc[1], wc[0], ws[1], ws[0]))
    return grid, tuple(out)
