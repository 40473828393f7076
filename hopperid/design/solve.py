"""The continuous search: the smallest change that meets clearance and settling.

Variables are ``u = log(v / v0)``; the cost is ``sum u^2``. The constraints are the slacks
of the one criterion (:mod:`hopperid.model.criterion`, docs/criterion.md) less the stated
margin, at every operating condition (one :class:`~hopperid.design.problem.Space` per
``--across`` grid point). With modes sorted by natural frequency, the feasible set is the
union over ``k = 0 .. n`` (the number of modes below the band, the same at every condition:
a mode cannot change sides without crossing the band) of
``{f_(1..k) <= LO (1 - R), f_(k+1..n) >= HI (1 + R), every decay rate >= ln 20 / T}``.
Sorted frequencies are continuous in the parameters, so each combination is a smooth
(piecewise at crossings) constrained problem; each is solved by SLSQP with
eigenvalue-perturbation gradients from several starts (the sets can be disconnected), and
the cheapest feasible answer wins. When none is feasible the same loop minimises the worst
violation instead: a proposal that meets the criterion with less than the margin is
feasible and says it is on its limit; otherwise the binding constraint is the one that
cannot be met even alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize

from hopperid.design.problem import Criteria, ModeSet, Space, Stack, meets, modes_each, \
    modes_over, stack_spaces
from hopperid.model.criterion import Criterion, clearance_slack, condition_slacks, settle_slack
from hopperid.model.modes import generalized_eigh, undamped_frequency_hz
from hopperid.model.poles import condition_gradients, split_modes

#: Limits are tightened by this fraction inside the solver, so answers meet them exactly.
SAFETY = 1e-5
#: SLSQP iterations per solve (feasible solves of the hopper take 20-50).
MAX_ITER = 60
#: The least-change best attempt may miss the limits by this much more (log units).
LOOSEN = 1e-4
#: A constraint whose slack (log units) is below this is reported as binding.
ACTIVE_TOL = 1e-3


@dataclass(frozen=True)
class Constraint:
    """One constraint at a design point (``slack >= 0`` when met, in log units).

    Attributes
    ----------
    kind : {"clearance", "settling", "robustness", "none"}
    mode : int
        1-based mode number in frequency order (0 for "none").
    slack : float
        The criterion's slack (:func:`hopperid.model.criterion.condition_slacks`), without
        the design's margins.
    text : str
    condition : tuple of (str, float)
        The operating condition (``--across`` values) where it is worst; () for the model's.
    """

    kind: str
    mode: int
    slack: float
    text: str
    condition: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class SearchResult:
    """The best design point found.

    Attributes
    ----------
    values : ndarray, shape (p,)
        Proposed parameter values [SI].
    feasible : bool
    below : int
        Number of modes placed below the band.
    cost : float
        ``sum log(v / v0)^2``.
    binding : Constraint
        The tightest constraint (when infeasible: the one that cannot be met).
    worst_violation : float
        Largest relative violation of the best attempt (0 when feasible) [-].
    solves : int
        SLSQP runs made.
    """

    values: np.ndarray
    feasible: bool
    below: int
    cost: float
    binding: Constraint
    worst_violation: float
    solves: int


#: The kinds of constraint.
BOTH = frozenset({"clearance", "settling"})
NONE: frozenset[str] = frozenset()


def as_spaces(space: Space | Sequence[Space]) -> tuple[Space, ...]:
    """One space per operating condition (a single space is the model's condition)."""
    return (space,) if isinstance(space, Space) else tuple(space)


def to_values(space: Space | Sequence[Space], u: np.ndarray) -> np.ndarray:
    """Parameter values [SI] of log-ratios ``u``, clipped into the bounds."""
    s = as_spaces(space)[0]
    return np.clip(s.initial * np.exp(u), s.lower, s.upper)


def modes_all(stack: Stack, values: np.ndarray) -> tuple[ModeSet, ...]:
    """The modes at ``values`` at every operating condition (one stacked eigenproblem)."""
    return split_modes(modes_over(stack, values))


class _Cache:
    """The condition slacks at every condition and their gradients w.r.t. ``u`` at the last
    ``u`` (SLSQP asks for cost, constraints and Jacobians at the same point): shapes
    (k, n, 3) and (k, n, 3, p) (:func:`~hopperid.model.criterion.condition_slacks` and
    :func:`~hopperid.model.poles.condition_gradients` of each condition's modes)."""

    def __init__(self, spaces: tuple[Space, ...], criterion: Criterion) -> None:
        self.spaces, self.stack, self.criterion = spaces, stack_spaces(spaces), criterion
        self.u, self.point = None, None

    def __call__(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.u is None or not np.array_equal(u, self.u):
            self.u = np.array(u, float)
            values = self.spaces[0].initial * np.exp(u)
            modes = modes_over(self.stack, values, True)
            self.point = (condition_slacks(modes.frequency_hz, modes.damping_ratio,
                                           self.criterion),
                          condition_gradients(modes) * values)
        return self.point


@lru_cache(maxsize=256)
def _picks(n: int, below: int | None, kinds: frozenset[str], settle: bool) -> tuple:
    """(mode, condition column) pairs of combination ``below`` for the kinds asked."""
    pick = []
    if "clearance" in kinds and below is not None:
        pick += [(j, 0) for j in range(below)] + [(j, 1) for j in range(below, n)]
    if "settling" in kinds and settle:
        pick += [(j, 2) for j in range(n)]
    out = tuple(np.array(x, int) for x in zip(*pick)) if pick else (np.zeros(0, int),) * 2
    for a in out:
        a.flags.writeable = False
    return out


def constraint_values(point: tuple[np.ndarray, np.ndarray], criteria: Criteria,
                      below: int | None, kinds: frozenset[str] = BOTH,
                      safety: float = SAFETY) -> tuple[np.ndarray, np.ndarray]:
    """Constraints ``g >= 0`` of combination ``below`` at every operating condition and
    their Jacobian w.r.t. ``u = log(v / v0)``: the criterion's condition slacks less the
    margins, condition by condition.

    ``point`` holds the condition slacks (k, n, 3) and their gradients w.r.t. ``u``
    (k, n, 3, p) (:class:`_Cache`). Modes ``1..below`` must be clear below the band, the
    others above (none when ``below`` is None); every mode must settle (when a settling
    time is set). ``kinds`` picks "clearance" and/or "settling".
    """
    slack, grad = point
    j, c = _picks(slack.shape[1], below, kinds, criteria.settle_s is not None)
    g = slack[:, j, c] - criteria.tightening - safety
    bad = ~np.isfinite(g)          # a mode that cannot resonate (overdamped): no constraint
    return (np.where(bad, 1e3, g).ravel(),
            np.where(bad[..., None], 0.0, grad[:, j, c]).reshape(-1, grad.shape[-1]))


def _box(space: Space) -> list[tuple[float, float]]:
    return list(zip(np.log(space.lower / space.initial), np.log(space.upper / space.initial)))


def _starts(space: Space, n_random: int, seed: int) -> list[np.ndarray]:
    box = np.array(_box(space))
    rng = np.random.default_rng(seed)
    return [np.clip(np.zeros(len(box)), box[:, 0], box[:, 1]),
            *rng.uniform(box[:, 0], box[:, 1], (n_random, len(box)))]


def _parts(cache: _Cache, criteria: Criteria, below: int | None, hard: frozenset[str],
           soft: frozenset[str], safety: float):
    """``u -> (g_hard, J_hard, g_soft, J_soft)``, kept for the last ``u`` (SLSQP asks for
    the values and the Jacobian at the same point)."""
    last: list = [None, None]

    def parts(u):
        if last[0] is None or not np.array_equal(u, last[0]):
            point = cache(u)
            last[:] = [np.array(u, float),
                       (*constraint_values(point, criteria, below, hard, safety),
                        *constraint_values(point, criteria, below, soft, safety))]
        return last[1]
    return parts


def _solve(cache: _Cache, criteria: Criteria, below: int | None, u0: np.ndarray, box: list,
           hard: frozenset[str], soft: frozenset[str] = NONE, shift: float = 0.0) -> np.ndarray:
    """Least ``sum u^2`` with the ``hard`` constraints met and the ``soft`` ones missed by
    at most ``shift`` (SLSQP)."""
    parts = _parts(cache, criteria, below, hard, soft, SAFETY)
    res = minimize(lambda u: (float(u @ u), 2 * u), u0, jac=True, method="SLSQP", bounds=box,
                   constraints=[{"type": "ineq", "fun": lambda u: np.concatenate(
                                     [parts(u)[0], parts(u)[2] + shift]),
                                 "jac": lambda u: np.vstack([parts(u)[1], parts(u)[3]])}],
                   options={"maxiter": MAX_ITER, "ftol": 1e-10})
    return np.clip(res.x, [b[0] for b in box], [b[1] for b in box])


def _least(g: np.ndarray) -> float:
    return float(g.min()) if g.size else np.inf


def _solve_minimax(cache: _Cache, criteria: Criteria, below: int | None, u0: np.ndarray,
                   box: list, hard: frozenset[str], soft: frozenset[str]
                   ) -> tuple[np.ndarray, float]:
    """Minimise the worst violation ``t`` of the ``soft`` constraints, ``g(u) + t >= 0``,
    keeping the ``hard`` ones; returns ``u`` and its worst soft violation."""
    parts = _parts(cache, criteria, below, hard, soft, 0.0)

    def fun(z):
        p = parts(z[:-1])
        return np.concatenate([p[0], p[2] + z[-1]])

    def dg(z):
        p = parts(z[:-1])
        return np.vstack([np.hstack([p[1], np.zeros((len(p[1]), 1))]),
                          np.hstack([p[3], np.ones((len(p[3]), 1))])])

    t0 = max(0.0, -_least(parts(u0)[2]))
    res = minimize(lambda z: (float(z[-1]), np.eye(len(z))[-1]), np.append(u0, t0), jac=True,
                   method="SLSQP", bounds=[*box, (None, None)],
                   constraints=[{"type": "ineq", "fun": fun, "jac": dg}],
                   options={"maxiter": 100, "ftol": 1e-10})
    u = np.clip(res.x[:-1], [b[0] for b in box], [b[1] for b in box])
    return u, -_least(parts(u)[2])


def _meets(modes: Sequence[ModeSet], criteria: Criteria, below: int | None,
           kinds: frozenset[str]) -> bool:
    for m in modes:
        clear, settles = meets(m, criteria)
        if not ((clear or below is None or "clearance" not in kinds)
                and (settles or "settling" not in kinds)):
            return False
    return True


def _clearance_text(k: int, f: float, slack: np.ndarray, crit) -> str:
    near = f"<= {crit.below_hz:.2f}" if slack[0] >= slack[1] else f">= {crit.above_hz:.2f}"
    return (f"clearance: mode {k} at {f:.2f} Hz must be <= {crit.below_hz:.2f} Hz or >= "
            f"{crit.above_hz:.2f} Hz (nearest limit {near} Hz)")


def _where(condition: tuple[tuple[str, float], ...]) -> str:
    return "" if not condition else " at " + ", ".join(f"{n} = {v:.4g}" for n, v in condition)


def constraints_at(modes: ModeSet, criteria: Criteria,
                   condition: tuple[tuple[str, float], ...] = ()) -> list[Constraint]:
    """Every mode's clearance and settling constraint, with the criterion's slack (no
    margins) and a sentence."""
    crit = criteria.criterion
    f, zeta = modes.frequency_hz, modes.damping_ratio
    cond = condition_slacks(f, zeta, crit)
    clear, settle = clearance_slack(f, zeta, crit), settle_slack(f, zeta, crit)
    out = []
    for k in range(len(f)):
        out.append(Constraint("clearance", k + 1, float(clear[k]),
                              _clearance_text(k + 1, f[k], cond[k], crit)
                              + _where(condition), condition))
        if crit.settle_s is not None:
            out.append(Constraint("settling", k + 1, float(settle[k]),
                                  f"settling: mode {k + 1} (zeta {100 * zeta[k]:.1f} % at "
                                  f"{f[k]:.2f} Hz) decays at {modes.decay_rate[k]:.3f} 1/s, "
                                  f"needs >= {crit.decay_rate_1_s:.3f} 1/s (ln 20 / "
                                  f"{crit.settle_s:g} s){_where(condition)}", condition))
    return out


def worst_cases(spaces: Sequence[Space], values: np.ndarray, criteria: Criteria
                ) -> list[Constraint]:
    """Per mode and kind, the constraint at the operating condition where it is tightest."""
    every = [c for s, m in zip(spaces, modes_each(spaces, values))
             for c in constraints_at(m, criteria, s.condition)]
    worst: dict[tuple[str, int], Constraint] = {}
    for c in every:
        key = (c.kind, c.mode)
        if key not in worst or c.slack < worst[key].slack:
            worst[key] = c
    return sorted(worst.values(), key=lambda c: (c.mode, c.kind))


def tightest(modes: ModeSet | Sequence[Space], criteria: Criteria,
             values: np.ndarray | None = None) -> Constraint:
    """The constraint with the least slack (over the conditions, given spaces and values);
    kind "none" when every one keeps more than the margins plus ``ACTIVE_TOL``. A proposal
    closer to a limit than its stated margin says so."""
    pool = constraints_at(modes, criteria) if isinstance(modes, ModeSet) else \
        worst_cases(modes, values, criteria)
    worst = min(pool, key=lambda c: c.slack)
    if worst.slack > criteria.tightening + ACTIVE_TOL:
        return Constraint("none", 0, worst.slack,
                          f"none: every constraint has slack (tightest: {worst.text})",
                          worst.condition)
    if worst.slack < max(np.log1p(criteria.limit_margin), 2 * ACTIVE_TOL) - ACTIVE_TOL:
        return replace(worst, text=worst.text + f" -- ON ITS LIMIT: {100 * np.expm1(worst.slack):.2f} "
                       f"% to spare, less than the stated margin {100 * criteria.limit_margin:g} %")
    return worst


def combination_screen(space: Space, criteria: Criteria, tol: float = 0.1) -> np.ndarray:
    """Screen each combination ``k`` (modes below the band) by what the bounds can reach.

    For stiffness and damping parameters (``dM = 0``, ``dC`` positive semi-definite) each
    sorted undamped frequency is monotone in the stiffnesses (Courant-Fischer), so its range
    is spanned by all stiffnesses at their lower and at their upper bounds. Returns the
    shortfall ``max(log(f_min(k) / LO(1-R)), log(HI(1+R) / f_max(k+1)))`` per ``k``, shape
    (n + 1,) (``<= log(1 + tol)``: worth solving; damping moves ``|lambda|`` a little).
    Without that structure (a mass varied) every combination gets 0.
    """
    n = len(space.M0)
    stiff = np.array([np.any(dc) and not np.any(db) for dc, db in zip(space.dC, space.dB)])
    if np.any(space.dM) or np.any(np.linalg.eigvalsh(space.dC[stiff]).min(initial=0) < -1e-9 *
                                  np.abs(space.dC).max()):
        return np.zeros(n + 1)
    freq = []
    for end in (space.lower, space.upper):
        values = np.where(stiff, end, space.initial)
        m, _, c = space.matrices(values)
        freq.append(undamped_frequency_hz(generalized_eigh(c, m)[0]))
    lo, hi = np.log(criteria.below_hz), np.log(criteria.above_hz)
    short = np.zeros(n + 1)
    for k in range(n + 1):
        down = np.log(freq[0][k - 1]) - lo if k > 0 else -np.inf
        up = hi - np.log(freq[1][k]) if k < n else -np.inf
        short[k] = max(down, up)
    return short - np.log1p(tol)


def _screen(spaces: tuple[Space, ...], criteria: Criteria) -> np.ndarray:
    """:func:`combination_screen` over every condition: the worst shortfall per ``k``."""
    return np.max([combination_screen(s, criteria) for s in spaces], axis=0)


def _feasible(cache: _Cache, criteria: Criteria, combos: list, kinds: frozenset[str],
              n_random: int, seed: int) -> tuple[tuple | None, int]:
    """Cheapest feasible ``(below, u)`` over the combinations and starts, and the solves."""
    best, solves, box = None, 0, _box(cache.spaces[0])
    for below in combos:
        for u0 in _starts(cache.spaces[0], n_random, seed + (below or 0)):
            u = _solve(cache, criteria, below, u0, box, kinds)
            solves += 1
            modes = modes_all(cache.stack, to_values(cache.spaces, u))
            if _meets(modes, criteria, below, kinds) and (best is None or u @ u < best[1] @ best[1]):
                best = (below, u)
    return best, solves


def search(space: Space | Sequence[Space], criteria: Criteria, n_random: int = 3,
           seed: int = 0, diagnose: bool = True) -> SearchResult:
    """Find the smallest change (``sum log(v / v0)^2``) that meets the criteria at every
    operating condition.

    Every slack must keep the stated margin (``criteria.limit_margin``). When nothing is
    feasible the binding criterion is found by solving clearance alone and settling alone;
    the best attempt keeps the criterion that can be met and minimises the worst violation
    of the other (of both when each alone is feasible). If that attempt meets the criterion
    itself, with less than the stated margin, it is the (feasible) proposal and its binding
    constraint says it is on its limit; otherwise the binding constraint is the one that
    cannot be met even alone (:func:`_binding`).

    Parameters
    ----------
    space : Space or sequence of Space
        The varied parameters, one space per operating condition (same names, values and
        bounds).
    criteria : Criteria
    n_random : int
        Random starts per combination besides the model itself.
    seed : int
        Seeds the random starts.
    diagnose : bool
        When nothing is feasible, find the binding criterion and the best attempt (else
        return the model itself, marked infeasible, at once).
    """
    spaces = as_spaces(space)
    cache, first = _Cache(spaces, criteria.criterion), spaces[0]
    start = modes_all(cache.stack, first.initial)
    if _meets(start, criteria, 0, BOTH):     # no change needed: the global minimum
        return SearchResult(first.initial.copy(), True, int(np.sum(
            start[0].frequency_hz <= criteria.below_hz)), 0.0,
            tightest(spaces, criteria, first.initial), 0.0, 0)
    short = _screen(spaces, criteria)
    combos = [k for k in range(len(short)) if short[k] <= 0]
    best, solves = _feasible(cache, criteria, combos, BOTH, n_random, seed)
    if best is not None:
        values = to_values(spaces, best[1])
        return SearchResult(values, True, best[0], float(best[1] @ best[1]),
                            tightest(spaces, criteria, values), 0.0, solves)
    if not diagnose:
        return SearchResult(first.initial, False, -1, 0.0,
                            tightest(spaces, criteria, first.initial), np.nan, solves)
    combos = combos or [int(k) for k in np.argsort(short)[:2]]
    attempt = _attempt(cache, criteria, combos, NONE, BOTH, n_random, seed)
    solves += attempt[3]
    if _meets(modes_all(cache.stack, attempt[1]), replace(criteria, limit_margin=0.0), 0, BOTH):
        # the criterion itself is met, with less than the stated margin: say so
        return SearchResult(attempt[1], True, int(attempt[0]), _cost(spaces, attempt[1]),
                            tightest(spaces, criteria, attempt[1]), 0.0, solves)
    hard, soft = NONE, frozenset({"clearance"})
    if criteria.settle_s is not None:
        alone, more = _feasible(cache, criteria, combos, frozenset({"clearance"}), 0, seed)
        solves += more
        if alone is not None:            # clearance alone is possible: is settling?
            ok, more = _feasible(cache, criteria, [None], frozenset({"settling"}), 0, seed)
            solves += more
            hard, soft = (frozenset({"clearance"}), frozenset({"settling"})) if ok is None \
                else (NONE, BOTH)
            combos = [alone[0]] if ok is None else combos
    if soft != BOTH:
        attempt = _attempt(cache, criteria, combos, hard, soft, n_random, seed)
        solves += attempt[3]
    below, values, worst = attempt[:3]
    return SearchResult(values, False, -1 if below is None else int(below),
                        _cost(spaces, values), _binding(cache, criteria, below, values, soft),
                        float(np.expm1(max(worst, 0.0))), solves)


def _cost(spaces: Sequence[Space], values: np.ndarray) -> float:
    u = np.log(values / spaces[0].initial)
    return float(u @ u)


def _least_change(cache: _Cache, criteria: Criteria, below: int | None, u: np.ndarray,
                  worst: float, hard: frozenset[str], soft: frozenset[str]) -> np.ndarray:
    """The smallest change that comes as close as the best attempt (soft limits loosened
    by its worst violation); the best attempt itself if that fails."""
    v = _solve(cache, criteria, below, u, _box(cache.spaces[0]), hard, soft, worst + LOOSEN)
    g = _parts(cache, criteria, below, hard, soft, 0.0)(v)
    ok = np.all(g[0] >= -LOOSEN) and np.all(g[2] >= -worst - 2 * LOOSEN)
    return v if ok else u


def _best_alone(cache: _Cache, criteria: Criteria, below: int | None, u0: np.ndarray,
                kind: str, mode: int) -> float:
    """The most slack one constraint (``kind`` of 0-based ``mode``, its worst condition)
    can have within the bounds, ignoring every other [log units]."""
    n = len(cache.spaces[0].M0)
    j, c = _picks(n, below if kind == "clearance" else None, frozenset({kind}), True)
    keep = j == mode

    def parts(z):
        slack, grad = cache(z[:-1])
        g = slack[:, j[keep], c[keep]].ravel() - z[-1]
        jac = grad[:, j[keep], c[keep]].reshape(len(g), -1)
        return g, np.hstack([jac, -np.ones((len(g), 1))])

    t0 = float(parts(np.append(u0, 0.0))[0].min())
    res = minimize(lambda z: (-float(z[-1]), -np.eye(len(z))[-1]), np.append(u0, t0),
                   jac=True, method="SLSQP", bounds=[*_box(cache.spaces[0]), (None, None)],
                   constraints=[{"type": "ineq", "fun": lambda z: parts(z)[0],
                                 "jac": lambda z: parts(z)[1]}],
                   options={"maxiter": 100, "ftol": 1e-10})
    return float(parts(np.append(res.x[:-1], 0.0))[0].min())


def _binding(cache: _Cache, criteria: Criteria, below: int | None, values: np.ndarray,
             soft: frozenset[str]) -> Constraint:
    """The binding constraint of an infeasible best attempt: among the violated ones of the
    ``soft`` kinds, the one that misses most even when it alone is optimised (it cannot be
    met within the bounds); the most violated one when each alone could be met (they
    conflict)."""
    pool = [c for c in worst_cases(cache.spaces, values, criteria)
            if c.kind in soft and c.slack < criteria.tightening]
    u = np.log(values / cache.spaces[0].initial)
    alone = [(_best_alone(cache, criteria, below, u, c.kind, c.mode - 1), c) for c in pool]
    unreachable = [(a, c) for a, c in alone if a < 0]
    if unreachable:
        a, c = min(unreachable, key=lambda x: x[0])
        best = (f"{np.exp(a) * criteria.criterion.decay_rate_1_s:.3f} 1/s"
                if c.kind == "settling" else f"{100 * np.expm1(a):+.1f} % to its limit")
        return replace(c, text=c.text + f"; it cannot be met within the bounds (at best "
                       f"{best}, whatever the other constraints)")
    c = min(pool or worst_cases(cache.spaces, values, criteria), key=lambda x: x.slack)
    return replace(c, text=c.text + "; each constraint could be met alone, not together")


def _attempt(cache: _Cache, criteria: Criteria, combos: list, hard: frozenset[str],
             soft: frozenset[str], n_random: int, seed: int) -> tuple:
    """The best attempt ``(below, values, worst, solves)``: the least worst violation of
    the ``soft`` constraints keeping the ``hard`` ones, then the least change as close."""
    best, box, solves = None, _box(cache.spaces[0]), 0
    for below in combos:
        for u0 in _starts(cache.spaces[0], n_random, seed + (below or 0)):
            u, worst = _solve_minimax(cache, criteria, below, u0, box, hard, soft)
            solves += 1
            if best is None or worst < best[2]:
                best = (below, u, worst)
    below, u, worst = best
    u = _least_change(cache, criteria, below, u, worst, hard, soft)
    return below, to_values(cache.spaces, u), worst, solves + 1
