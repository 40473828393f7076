"""The continuous search: the smallest change that meets clearance and settling.

Variables are ``u = log(v / v0)``; the cost is ``sum u^2``. With modes sorted by natural
frequency, the feasible set is the union over ``k = 0 .. n`` (the number of modes below the
band) of ``{f_(k) <= LO (1 - R), f_(k+1) >= HI (1 + R), every decay rate >= ln 20 / T}``.
Sorted frequencies are continuous in the parameters, so each combination is a smooth
(piecewise at crossings) constrained problem; each is solved by SLSQP with
eigenvalue-perturbation gradients from several starts (the sets can be disconnected), and
the cheapest feasible answer wins. When none is feasible the same loop minimises the worst
relative violation instead and reports the constraint that binds.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from hopperid.design.problem import Criteria, ModeSet, Space, meets, modes_at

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
    kind : {"clearance", "settling", "none"}
    mode : int
        1-based mode number in frequency order (0 for "none").
    slack : float
        ``log(limit / f)``, ``log(f / limit)`` or ``log(rate / required rate)``.
    text : str
    """

    kind: str
    mode: int
    slack: float
    text: str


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
        The tightest constraint (most violated when infeasible).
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


def to_values(space: Space, u: np.ndarray) -> np.ndarray:
    """Parameter values [SI] of log-ratios ``u``, clipped into the bounds."""
    return np.clip(space.initial * np.exp(u), space.lower, space.upper)


class _Cache:
    """Modes with gradients at the last ``u`` (SLSQP asks for cost, constraints and
    Jacobians at the same point)."""

    def __init__(self, space: Space) -> None:
        self.space, self.u, self.modes = space, None, None

    def __call__(self, u: np.ndarray) -> ModeSet:
        if self.u is None or not np.array_equal(u, self.u):
            self.u = np.array(u, float)
            self.modes = modes_at(self.space, self.space.initial * np.exp(u), gradients=True)
        return self.modes


def _limits(criteria: Criteria, safety: float) -> tuple[float, float, float]:
    return (np.log(criteria.below_hz * (1 - safety)), np.log(criteria.above_hz * (1 + safety)),
            np.log(criteria.decay_rate * (1 + safety)) if criteria.decay_rate > 0 else -np.inf)


def constraint_values(modes: ModeSet, values: np.ndarray, criteria: Criteria,
                      below: int | None, safety: float = SAFETY, settling: bool = True
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Constraints ``g >= 0`` of combination ``below`` and their Jacobian w.r.t. ``u``.

    Rows: the highest mode below (if any), the lowest mode above (if any; neither when
    ``below`` is None), then every mode's decay rate (when settling is required and
    ``settling``), in frequency order.
    """
    lo, hi, rate = _limits(criteria, safety)
    logf = np.log(modes.frequency_hz)
    jf = modes.dlog_frequency * values[None, :]
    rows, jac = [], []
    if below is None:
        below = -1
    elif below > 0:
        rows.append(lo - logf[below - 1])
        jac.append(-jf[below - 1])
    if 0 <= below < len(logf):
        rows.append(logf[below] - hi)
        jac.append(jf[below])
    if np.isfinite(rate) and settling:
        rows += list(np.log(modes.decay_rate) - rate)
        jac += list(modes.dlog_decay * values[None, :])
    return np.array(rows), np.array(jac)


def _box(space: Space) -> list[tuple[float, float]]:
    return list(zip(np.log(space.lower / space.initial), np.log(space.upper / space.initial)))


def _starts(space: Space, n_random: int, seed: int) -> list[np.ndarray]:
    box = np.array(_box(space))
    rng = np.random.default_rng(seed)
    return [np.clip(np.zeros(len(box)), box[:, 0], box[:, 1]),
            *rng.uniform(box[:, 0], box[:, 1], (n_random, len(box)))]


def _g_and_jac(cache: _Cache, criteria: Criteria, below: int | None, settling: bool,
               safety: float):
    def parts(u):
        return constraint_values(cache(u), cache.space.initial * np.exp(u), criteria, below,
                                 safety, settling)
    return parts


def _solve_combo(cache: _Cache, criteria: Criteria, below: int | None, u0: np.ndarray,
                 box: list, settling: bool = True) -> np.ndarray:
    """Least ``sum u^2`` meeting combination ``below``'s constraints (SLSQP)."""
    parts = _g_and_jac(cache, criteria, below, settling, SAFETY)
    res = minimize(lambda u: (float(u @ u), 2 * u), u0, jac=True, method="SLSQP", bounds=box,
                   constraints=[{"type": "ineq", "fun": lambda u: parts(u)[0],
                                 "jac": lambda u: parts(u)[1]}],
                   options={"maxiter": MAX_ITER, "ftol": 1e-10})
    return np.clip(res.x, [b[0] for b in box], [b[1] for b in box])


def _solve_minimax(cache: _Cache, criteria: Criteria, below: int | None, u0: np.ndarray,
                   box: list, settling: bool = True) -> tuple[np.ndarray, float]:
    """Minimise the worst violation ``t`` of combination ``below``: ``g(u) + t >= 0``."""
    parts = _g_and_jac(cache, criteria, below, settling, 0.0)

    def dg(z):
        jac = parts(z[:-1])[1]
        return np.hstack([jac, np.ones((len(jac), 1))])

    t0 = max(0.0, float(-parts(u0)[0].min()))
    res = minimize(lambda z: (float(z[-1]), np.eye(len(z))[-1]), np.append(u0, t0), jac=True,
                   method="SLSQP", bounds=[*box, (None, None)],
                   constraints=[{"type": "ineq", "fun": lambda z: parts(z[:-1])[0] + z[-1],
                                 "jac": dg}],
                   options={"maxiter": 100, "ftol": 1e-10})
    u = np.clip(res.x[:-1], [b[0] for b in box], [b[1] for b in box])
    return u, float(-parts(u)[0].min())


def _meets(modes: ModeSet, criteria: Criteria, below: int | None, settling: bool) -> bool:
    clear, settles = meets(modes, criteria)
    return (clear or below is None) and (settles or not settling)


def constraints_at(modes: ModeSet, criteria: Criteria) -> list[Constraint]:
    """Every mode's clearance and settling constraint, with slack and a sentence."""
    out = []
    lo, hi = criteria.below_hz, criteria.above_hz
    for k, (f, rate) in enumerate(zip(modes.frequency_hz, modes.decay_rate), start=1):
        slack = max(np.log(lo / f), np.log(f / hi))
        where = f"<= {lo:.2f} Hz" if np.log(lo / f) >= np.log(f / hi) else f">= {hi:.2f} Hz"
        out.append(Constraint("clearance", k, float(slack),
                              f"clearance: mode {k} at {f:.2f} Hz must be <= {lo:.2f} Hz or "
                              f">= {hi:.2f} Hz (nearest limit {where})"))
        if criteria.decay_rate > 0:
            need = criteria.decay_rate
            out.append(Constraint("settling", k, float(np.log(rate / need)),
                                  f"settling: mode {k} (zeta {100 * modes.damping_ratio[k - 1]:.1f} %"
                                  f" at {f:.2f} Hz) decays at {rate:.3f} 1/s, needs >= "
                                  f"{need:.3f} 1/s (ln 20 / {criteria.settle_s:g} s)"))
    return out


def tightest(modes: ModeSet, criteria: Criteria) -> Constraint:
    """The constraint with the least slack, or kind "none" when all have room to spare."""
    worst = min(constraints_at(modes, criteria), key=lambda c: c.slack)
    if worst.slack > ACTIVE_TOL:
        return Constraint("none", 0, worst.slack,
                          f"none: every constraint has slack (tightest: {worst.text})")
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
    import scipy.linalg

    n = len(space.M0)
    stiff = np.array([np.any(dc) and not np.any(db) for dc, db in zip(space.dC, space.dB)])
    if np.any(space.dM) or np.any(np.linalg.eigvalsh(space.dC[stiff]).min(initial=0) < -1e-9 *
                                  np.abs(space.dC).max()):
        return np.zeros(n + 1)
    freq = []
    for end in (space.lower, space.upper):
        values = np.where(stiff, end, space.initial)
        m, _, c = space.matrices(values)
        freq.append(np.sqrt(np.clip(scipy.linalg.eigh(c, m, eigvals_only=True), 0, None)) / (2 * np.pi))
    lo, hi = np.log(criteria.below_hz), np.log(criteria.above_hz)
    short = np.zeros(n + 1)
    for k in range(n + 1):
        down = np.log(freq[0][k - 1]) - lo if k > 0 else -np.inf
        up = hi - np.log(freq[1][k]) if k < n else -np.inf
        short[k] = max(down, up)
    return short - np.log1p(tol)


def _least_change(space: Space, criteria: Criteria, cache: _Cache, below: int | None,
                  u: np.ndarray, worst: float, settling: bool) -> np.ndarray:
    """The smallest change that comes as close as the best attempt (limits loosened by its
    worst violation); the best attempt itself if that fails."""
    loose = replace(criteria, margin=criteria.margin - worst - LOOSEN)
    v = _solve_combo(cache, loose, below, u, _box(space), settling)
    modes = modes_at(space, to_values(space, v))
    return v if _meets(modes, loose, below, settling) else u


def _feasible(space: Space, criteria: Criteria, cache: _Cache, combos: list, settling: bool,
              n_random: int, seed: int) -> tuple[tuple | None, int]:
    """Cheapest feasible ``(below, u)`` over the combinations and starts, and the solves."""
    best, solves, box = None, 0, _box(space)
    for below in combos:
        for u0 in _starts(space, n_random, seed + (below or 0)):
            u = _solve_combo(cache, criteria, below, u0, box, settling)
            solves += 1
            modes = modes_at(space, to_values(space, u))
            if _meets(modes, criteria, below, settling) and (best is None or u @ u < best[1] @ best[1]):
                best = (below, u)
    return best, solves


def search(space: Space, criteria: Criteria, n_random: int = 3, seed: int = 0,
           diagnose: bool = True) -> SearchResult:
    """Find the smallest change (``sum log(v / v0)^2``) that meets the criteria.

    When nothing is feasible the binding criterion is found by solving clearance alone and
    settling alone; the best attempt minimises the worst violation of the binding one
    (of both when each alone is feasible).

    Parameters
    ----------
    space : Space
    criteria : Criteria
    n_random : int
        Random starts per combination besides the model itself.
    seed : int
        Seeds the random starts.
    diagnose : bool
        When nothing is feasible, find the binding criterion and the best attempt (else
        return the model itself, marked infeasible, at once).
    """
    cache = _Cache(space)
    start = modes_at(space, space.initial)
    if all(meets(start, criteria)):     # no change needed: the global minimum
        return SearchResult(space.initial.copy(), True, int(np.sum(
            start.frequency_hz <= criteria.below_hz)), 0.0, tightest(start, criteria), 0.0, 0)
    short = combination_screen(space, criteria)
    combos = [k for k in range(len(short)) if short[k] <= 0]
    best, solves = _feasible(space, criteria, cache, combos, True, n_random, seed)
    if best is not None:
        values = to_values(space, best[1])
        return SearchResult(values, True, best[0], float(best[1] @ best[1]),
                            tightest(modes_at(space, values), criteria), 0.0, solves)
    if not diagnose:
        modes = modes_at(space, space.initial)
        return SearchResult(space.initial, False, -1, 0.0, tightest(modes, criteria), np.nan,
                            solves)
    combos = combos or [int(k) for k in np.argsort(short)[:2]]
    settling = True
    if criteria.decay_rate > 0:
        alone, more = _feasible(space, criteria, cache, combos, False, 0, seed)
        solves += more
        if alone is not None:            # clearance alone is possible: is settling?
            ok, more = _feasible(space, criteria, cache, [None], True, 0, seed)
            solves += more
            combos, settling = ([None], True) if ok is None else (combos, True)
        else:
            settling = False
    return _best_attempt(space, criteria, cache, combos, settling, n_random, seed, solves)


def _best_attempt(space: Space, criteria: Criteria, cache: _Cache, combos: list,
                  settling: bool, n_random: int, seed: int, solves: int) -> SearchResult:
    best, box = None, _box(space)
    for below in combos:
        for u0 in _starts(space, n_random, seed + (below or 0)):
            u, worst = _solve_minimax(cache, criteria, below, u0, box, settling)
            solves += 1
            if best is None or worst < best[2]:
                best = (below, u, worst)
    below, u, worst = best
    u = _least_change(space, criteria, cache, below, u, worst, settling)
    values = to_values(space, u)
    kinds = {"clearance"} if not settling else {"settling"} if below is None else \
        {"clearance", "settling"}
    binding = min((c for c in constraints_at(modes_at(space, values), criteria)
                   if c.kind in kinds), key=lambda c: c.slack)
    return SearchResult(values, False, -1 if below is None else int(below), float(u @ u),
                        binding, float(np.expm1(max(worst, 0.0))), solves)
