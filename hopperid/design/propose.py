"""``design``: which supports keep the hopper clear of resonance (the orchestrator).

Runs the continuous search (:mod:`hopperid.design.solve`), tightens it until a proposal is
clear with 95 % probability when an uncertainty is given (:mod:`hopperid.design.robust`), or
picks catalogue parts (:mod:`hopperid.design.catalogue`), then adds the sensitivities and
the forced response (:mod:`hopperid.design.response`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from hopperid.design.catalogue import Catalogue, CatalogueChoice, choose_parts
from hopperid.design.problem import DEFAULT_MARGIN, DEFAULT_VARY, Criteria, ModeSet, Space, apply, \
    design_space, meets, mode_set, modes_at
from hopperid.design.response import ForcedResponse, Sensitivity, forced_response, sensitivity
from hopperid.design.robust import CONFIDENCE_Z, TARGET_PROBABILITY, Probability, \
    Uncertainty, probability
from hopperid.design.solve import Constraint, SearchResult, search, tightest, worst_cases
from hopperid.errors import DesignError
from hopperid.model import Model, assemble, set_parameters
from hopperid.model.conditions import Across, Condition, Grid, check_across, conditions, \
    initial_axes, refine, slack_evaluator

#: Robust tightening: at most this many searches; growing steps and the final bracket at
#: least this wide [log units].
ROBUST_STEPS = 12
#: Random starts per combination in each robust step.
ROBUST_STARTS = 1
ROBUST_MIN_STEP = 0.002
#: At most this many rounds of search and grid refinement over the operating conditions.
ACROSS_ROUNDS = 4


@dataclass(frozen=True)
class Robustness:
    """How the robust design went.

    Attributes
    ----------
    probability : Probability
        Of the final proposal, under the uncertainty (Monte Carlo).
    margin : float
        Extra margin (log units) the limits were tightened by [-].
    met : bool
        ``probability.lower_bound >= target``.
    target : float
    uncertainty : Uncertainty
    """

    probability: Probability
    margin: float
    met: bool
    target: float
    uncertainty: Uncertainty


@dataclass(frozen=True)
class Operating:
    """The operating conditions of a design over ``--across`` ranges.

    Attributes
    ----------
    grid : Grid
        The certified grid (:mod:`hopperid.model.conditions`).
    worst : tuple of Constraint
        Per mode and kind (clearance, settling), the constraint at its worst condition.
    modes : tuple of ModeSet
        The proposal's modes at the lightest and heaviest condition (the grid's first and
        last points).
    rounds : int
        Design rounds (search, then grid refinement) made.
    """

    grid: Grid
    worst: tuple[Constraint, ...]
    modes: tuple[ModeSet, ...]
    rounds: int


@dataclass(frozen=True)
class Design:
    """A design proposal and what it changes.

    Attributes
    ----------
    feasible : bool
        The proposal meets clearance and settling (with the required probability when
        robust, and with the parts chosen when from a catalogue).
    criteria : Criteria
    names : tuple of str
        Varied parameters.
    initial, proposal, lower, upper : ndarray, shape (p,)
        Model values, proposed values and bounds [SI].
    model : Model
        The proposed model.
    modes_before, modes : ModeSet
        The model's and the proposal's modes.
    binding : Constraint
        The tightest constraint (the most violated one of the best attempt when infeasible).
    worst_violation : float
        How far the best attempt misses its limits, relative [-] (0 when feasible).
    below : int
        Modes placed below the band (-1: not determined).
    solves : int
    sensitivity : Sensitivity
        At the proposal.
    response : ForcedResponse or None
    robust : Robustness or None
    parts : CatalogueChoice or None
    operating : Operating or None
        The operating conditions (``across``) the proposal was designed and checked for.
    """

    feasible: bool
    criteria: Criteria
    names: tuple[str, ...]
    initial: np.ndarray
    proposal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    model: Model
    modes_before: ModeSet
    modes: ModeSet
    binding: Constraint
    worst_violation: float
    below: int
    solves: int
    sensitivity: Sensitivity
    response: ForcedResponse | None
    robust: Robustness | None = None
    parts: CatalogueChoice | None = None
    operating: Operating | None = None


def _robust_step(model: Model, space: Space, criteria: Criteria, uncertainty: Uncertainty,
                 margin: float, samples: int, seed: int
                 ) -> tuple[SearchResult, Robustness | None, float]:
    """One tightened search and its Monte Carlo check: (result, robustness, shortfall)."""
    result = search(space, replace(criteria, margin=margin), n_random=ROBUST_STARTS, seed=seed,
                    diagnose=False)
    if not result.feasible:
        return result, None, np.inf
    prob, need = probability(apply(model, space, result.values), uncertainty, criteria,
                             samples, seed)
    return result, Robustness(prob, margin, prob.lower_bound >= TARGET_PROBABILITY,
                              TARGET_PROBABILITY, uncertainty), need


def _next_margin(margin: float, need: float, unmet: float, met: float | None,
                 bad: float | None) -> float:
    """The next margin to try: grow by ``need``, or bisect the bracket found so far."""
    upper = met if met is not None else bad
    if upper is None:
        return margin + max(need, ROBUST_MIN_STEP)
    grown = margin + max(need, ROBUST_MIN_STEP) if met is None else np.inf
    return min(grown, 0.5 * (unmet + upper))


def robust_search(model: Model, space: Space, criteria: Criteria, uncertainty: Uncertainty,
                  samples: int = 2000, seed: int = 0) -> tuple[SearchResult, Robustness]:
    """Tighten the limits until the proposal is clear with >= 95 % probability.

    The margin grows by the 97.5 % quantile of the sampled worst violation until the
    probability's lower confidence bound reaches the target, bisecting back when the
    tightened problem has no solution, then is bisected down to the smallest margin that
    still reaches it (the least change). When no feasible margin reaches it, the most
    probable feasible proposal is kept (``met`` False).
    """
    margin, unmet, met, bad, best = 0.0, 0.0, None, None, None
    for _ in range(ROBUST_STEPS):
        result, robust, need = _robust_step(model, space, criteria, uncertainty, margin,
                                            samples, seed)
        if robust is None:
            bad = margin
        elif robust.met:
            met = (result, robust)
        else:
            unmet = margin
            if best is None or robust.probability.probability > best[1].probability.probability:
                best = (result, robust)
        upper = met[1].margin if met is not None else bad
        if margin == 0.0 and robust is None or upper is not None and upper - unmet <= ROBUST_MIN_STEP:
            break
        margin = _next_margin(margin, need, unmet, None if met is None else met[1].margin, bad)
    if met is not None:
        return met
    if best is None:
        return search(space, criteria, seed=seed), Robustness(
            Probability(0.0, 0.0, 0.0, 0.0, 0.0, 0, seed), 0.0, False, TARGET_PROBABILITY,
            uncertainty)
    return best


def _robust_binding(robust: Robustness) -> Constraint:
    p = robust.probability
    return Constraint("robustness", 0, p.lower_bound - robust.target,
                      f"robustness: the most robust feasible proposal is clear with probability "
                      f"{p.probability:.3f} (lower bound {p.lower_bound:.3f}), below the "
                      f"required {robust.target:.2f}")


def _condition_spaces(model: Model, vary: Sequence[str], bounds, grid_conditions,
                      cache: dict) -> list[Space]:
    """One design space per operating condition (same varied values and bounds)."""
    out = []
    for cond in grid_conditions:
        if cond not in cache:
            space = design_space(set_parameters(model, dict(cond)), vary, bounds)
            cache[cond] = replace(space, condition=cond)
        out.append(cache[cond])
    return out


def _check_across_use(model: Model, across: Sequence[Across], names: Sequence[str],
                      uncertainty, catalogue) -> None:
    check_across(model, across)
    from hopperid.model.parameters import resolve

    for a in across:
        for n in names:
            if set(resolve(model, a.name)) & set(resolve(model, n)):
                raise DesignError(f"--across {a.name} and --vary {n} set the same element; "
                                  "an operating condition cannot be designed")
    if uncertainty is not None or catalogue is not None:
        raise DesignError("--across with --uncertainty or --catalogue is not supported: "
                          "design across the conditions, or robustly at one")


def operating_search(model: Model, space: Space, criteria: Criteria,
                     across: Sequence[Across], seed: int = 0) -> tuple[SearchResult, Operating]:
    """Search at every condition of a grid over ``across``, refining the grid around the
    proposal (:func:`hopperid.model.conditions.refine`) and searching again until the grid
    holds (at most :data:`ACROSS_ROUNDS` rounds)."""
    bounds = dict(zip(space.names, zip(space.lower, space.upper)))
    cache: dict[Condition, Space] = {}
    axes = initial_axes(across)
    for rounds in range(1, ACROSS_ROUNDS + 1):
        spaces = _condition_spaces(model, space.names, bounds, conditions(across, axes), cache)
        result = search(spaces, criteria, seed=seed)
        grid = refine(across, slack_evaluator(apply(model, space, result.values),
                                              criteria.criterion), axes)
        if not result.feasible or all(len(a) == len(b) for a, b in zip(axes, grid.axes)):
            break
        axes = grid.axes
    spaces = _condition_spaces(model, space.names, bounds, grid.conditions, cache)
    ends = tuple(modes_at(s, result.values, gradients=False) for s in (spaces[0], spaces[-1]))
    if result.feasible:
        result = replace(result, binding=tightest(spaces, criteria, result.values))
    return result, Operating(grid, tuple(worst_cases(spaces, result.values, criteria)), ends,
                             rounds)


def design(model: Model, band_hz: tuple[float, float], clearance: float,
           settle_s: float | None = None, vary: Sequence[str] = DEFAULT_VARY,
           bounds: Mapping[str, tuple[float, float]] | None = None,
           uncertainty: Uncertainty | None = None, catalogue: Catalogue | None = None,
           samples: int = 2000, seed: int = 0, across: Sequence[Across] = (),
           margin: float = DEFAULT_MARGIN) -> Design:
    """Propose the smallest change of the varied parameters that keeps every mode clear of
    the operating band and settling in time, at every operating condition.

    Parameters
    ----------
    model : Model
    band_hz : (float, float)
        Operating band ``(LO, HI)`` [Hz].
    clearance : float
        ``R``: every mode at ``f <= LO (1 - R)`` or ``f >= HI (1 + R)``, its half-power
        band off the band (the criterion of :mod:`hopperid.model.criterion`) [-].
    settle_s : float, optional
        ``T``: every mode decays to 5 % within it, ``zeta 2 pi f >= ln 20 / T`` [s].
    vary : sequence of str
        Parameter names (as ``update --free``); default the six shared support parameters.
    bounds : mapping of name -> (low, high), optional
        [SI]; default x0.5-x2 stiffness, x0.25-x4 damping.
    uncertainty : Uncertainty, optional
        Make the proposal clear with >= 95 % probability (Monte Carlo, ``samples``).
    catalogue : Catalogue, optional
        Choose real mounts for the supports addressed by ``vary``.
    samples, seed : int
        Monte Carlo samples and seed (random starts are seeded too).
    across : sequence of Across
        Operating ranges (``fill.m`` 0.5-10 kg: from a nearly empty hopper to a full one):
        the proposal must meet the criteria at every value.
    margin : float
        The stated margin kept off every limit, a fraction (default 2 %) [-].

    Returns
    -------
    Design
        ``feasible`` False (with the binding constraint and how close the best attempt
        comes) when nothing in the bounds meets the criteria.
    """
    if samples < 1:
        raise DesignError(f"--samples {samples} must be >= 1")
    criteria = Criteria((float(band_hz[0]), float(band_hz[1])), float(clearance), settle_s,
                        limit_margin=float(margin))
    space = design_space(model, vary, bounds)
    robust = parts = operating = None
    if across:
        _check_across_use(model, across, space.names, uncertainty, catalogue)
        result, operating = operating_search(model, space, criteria, across, seed)
    elif catalogue is not None:
        parts = choose_parts(model, space, criteria, catalogue, uncertainty, samples, seed)
        result = parts.result
    elif uncertainty is not None:
        result, robust = robust_search(model, space, criteria, uncertainty, samples, seed)
        if result.feasible and not robust.met:
            result = replace(result, feasible=False, binding=_robust_binding(robust))
        elif robust.margin > 0:
            note = f" (limits tightened by the robust margin, {100 * np.expm1(robust.margin):.1f} %)"
            result = replace(result, binding=replace(result.binding,
                                                     text=result.binding.text + note))
    else:
        result = search(space, criteria, seed=seed)
    proposed = parts.model if parts is not None else apply(model, space, result.values)
    modes = modes_at(space, result.values, gradients=True)
    lm = assemble(model)
    return Design(result.feasible, criteria, space.names, space.initial, result.values,
                  space.lower, space.upper, proposed, mode_set(lm.M, lm.B, lm.C), modes,
                  result.binding, result.worst_violation, result.below, result.solves,
                  sensitivity(modes, space.names, result.values),
                  forced_response(model, proposed, criteria.band_hz), robust, parts, operating)


def check(design_: Design) -> tuple[bool, bool]:
    """``(clear, settles)`` of the proposal by the criterion itself (without the design's
    margins), from a fresh modal analysis of its model, at every grid condition too when
    designed ``across`` a range.

    Parameters
    ----------
    design_ : Design
        A proposal from :func:`design`.
    """
    itself = replace(design_.criteria, margin=0.0, limit_margin=0.0)
    models = [design_.model] + ([set_parameters(design_.model, dict(c))
                                 for c in design_.operating.grid.conditions]
                                if design_.operating is not None else [])
    verdicts = []
    for m in models:
        lm = assemble(m)
        verdicts.append(meets(mode_set(lm.M, lm.B, lm.C), itself))
    return all(v[0] for v in verdicts), all(v[1] for v in verdicts)


__all__ = ["CONFIDENCE_Z", "Design", "Operating", "Robustness", "check", "design", "robust_search"]
