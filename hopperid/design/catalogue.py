"""Designs from a catalogue of real mounts: a part number per support (discrete search).

Catalogue file (TOML)::

    [[mount]]
    part = "AV-35-80"                                  # part number
    stiffness_n_m = { x = 35e3, y = 35e3, z = 80e3 }   # per axis [N/m]
    damping_n_s_m = { x = 98.0, y = 67.0, z = 47.0 }   # per axis [N s/m]
    tolerance = 0.10                                   # +- fraction, uniform (optional, 0)

The varied names define the slots: names addressing the same elements form one slot (the
default six shared support names: one part for all four supports; ``support.3.*``: a part
for support 3). A slot's names must cover stiffness and damping on each of its axes, since
a part sets all of them. Every assignment of parts within the bounds is enumerated, cheapest
first (sum of squared log ratios to the model); the first that meets the criterion (without
the continuous design's stated margin: a part's margin is its tolerance; one closer to a
limit than that margin is reported on its limit) nominally
and, under the parts' tolerances (and the update's uncertainty, if given), with a 95 %
lower confidence bound, is the answer.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hopperid.design.problem import Criteria, Space, apply, meets, modes_at
from hopperid.design.robust import TARGET_PROBABILITY, Probability, Uncertainty, \
    factor_probability, sample_factors
from hopperid.design.solve import SearchResult, constraints_at, tightest
from hopperid.errors import DesignError
from hopperid.model import Model
from hopperid.model.parameters import resolve
from hopperid.model.spec import AXES
from hopperid.tomlfile import ListOf, Number, Table, Where, check, read_toml

#: Enumerate at most this many part assignments.
MAX_ASSIGNMENTS = 50_000
#: Check the probability of at most this many nominally feasible assignments.
MAX_PROBABILITY_CHECKS = 20


@dataclass(frozen=True)
class Part:
    """One mount: ``stiffness_n_m`` [N/m] and ``damping_n_s_m`` [N s/m] per axis x, y, z
    (absent axes 0), ``tolerance`` +- fraction (uniform)."""

    part: str
    stiffness_n_m: tuple[float, float, float]
    damping_n_s_m: tuple[float, float, float]
    tolerance: float = 0.0


@dataclass(frozen=True)
class Catalogue:
    """The parts available, as read from a catalogue file."""

    parts: tuple[Part, ...]
    source: str = ""


@dataclass(frozen=True)
class CatalogueChoice:
    """Parts chosen per slot.

    Attributes
    ----------
    slots : tuple of tuple of str
        Element names of each slot (sharing one part).
    parts : tuple of str
        Part number per slot.
    model : Model
        The model with the parts fitted.
    result : SearchResult
    probability : Probability or None
        Under tolerance and uncertainty (None when neither applies).
    assignments : int
        Assignments enumerated (within bounds).
    excluded : int
        Assignments outside the bounds.
    """

    slots: tuple[tuple[str, ...], ...]
    parts: tuple[str, ...]
    model: Model
    result: SearchResult
    probability: Probability | None
    assignments: int
    excluded: int


_AXIS_VALUES = Table(dict.fromkeys(AXES, Number(at_least=0)))
_FILE = Table({"mount": ListOf(Table({"part": str, "stiffness_n_m": _AXIS_VALUES,
                                      "damping_n_s_m": _AXIS_VALUES, "tolerance": float},
                                     required=("part", "stiffness_n_m", "damping_n_s_m")))},
              required=("mount",))


def _axes(table: dict[str, float], where: Where) -> tuple[float, float, float]:
    if not table:
        raise where.fail("must be a table of axes, e.g. { x = 35e3 }")
    x, y, z = (table.get(axis, 0.0) for axis in AXES)
    return x, y, z


def _part(entry: dict, where: Where) -> Part:
    if not entry["part"]:
        raise where.at("part").fail("must be a part number, got ''")
    tol = entry.get("tolerance", 0.0)
    if not 0 <= tol < 1:
        raise where.at("tolerance").fail(f"must be in [0, 1), got {tol!r}")
    return Part(entry["part"], _axes(entry["stiffness_n_m"], where.at("stiffness_n_m")),
                _axes(entry["damping_n_s_m"], where.at("damping_n_s_m")), tol)


def read_catalogue(path: str | Path) -> Catalogue:
    """Read a catalogue file (format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The catalogue TOML file.

    Raises
    ------
    DesignError
        Not TOML, no ``[[mount]]``, a missing or bad key (named with file and entry).
    """
    top = Where(path, DesignError)
    mounts = check(read_toml(path, DesignError), _FILE, top)["mount"]
    if not mounts:
        raise top.at("mount").fail("no [[mount]] entries")
    parts = [_part(entry, top.at("mount").at(i)) for i, entry in enumerate(mounts)]
    names = [p.part for p in parts]
    if len(set(names)) != len(names):
        raise DesignError(f"{path}: a part number appears twice")
    return Catalogue(tuple(parts), str(path))


def slots(model: Model, space: Space) -> tuple[list[tuple[int, ...]], list[tuple[int, str, int]]]:
    """Slots (element indices sharing a part) and, per varied name, ``(slot, kind, axis)``.

    Raises
    ------
    DesignError
        A varied name that is not an element stiffness or damping, or a slot whose names
        do not cover stiffness and damping on every axis of its elements.
    """
    groups: list[tuple[int, ...]] = []
    where = []
    for name in space.names:
        targets = resolve(model, name)
        if any(t.kind != "element" for t in targets):
            raise DesignError(f"--catalogue: {name!r} is not a mount stiffness or damping")
        elements = tuple(sorted({t.index for t in targets}))
        if elements not in groups:
            groups.append(elements)
        t = targets[0]
        where.append((groups.index(elements), t.attr,
                      AXES.index(model.elements[t.index].axes[t.axis])))
    for s, elements in enumerate(groups):
        need = {(k, AXES.index(a)) for k in "cb" for a in model.elements[elements[0]].axes}
        have = {(k, a) for slot, k, a in where if slot == s}
        if need - have:
            names = ", ".join(model.elements[e].name for e in elements)
            raise DesignError(f"--catalogue: a part sets stiffness and damping on every axis; "
                              f"vary all of them for {names} (e.g. --vary "
                              f"{model.elements[elements[0]].name}.*)")
    return groups, where


def _values(parts: tuple[Part, ...], where: list[tuple[int, str, int]]) -> np.ndarray:
    return np.array([(parts[s].stiffness_n_m if k == "c" else parts[s].damping_n_s_m)[a]
                     for s, k, a in where])


def _assignments(catalogue: Catalogue, space: Space, n_slots: int, where) -> tuple[list, int]:
    count = len(catalogue.parts) ** n_slots
    if count > MAX_ASSIGNMENTS:
        raise DesignError(f"--catalogue: {len(catalogue.parts)} parts for {n_slots} supports "
                          f"make {count} combinations (at most {MAX_ASSIGNMENTS}); vary fewer "
                          "supports or shorten the catalogue")
    inside, excluded = [], 0
    for combo in itertools.product(catalogue.parts, repeat=n_slots):
        v = _values(combo, where)
        if np.all(v >= space.lower * (1 - 1e-12)) and np.all(v <= space.upper * (1 + 1e-12)):
            inside.append((float(np.sum(np.log(v / space.initial) ** 2)), combo, v))
        else:
            excluded += 1
    inside.sort(key=lambda item: item[0])
    return inside, excluded


def _tolerance_draws(model: Model, combo: tuple[Part, ...], slots_: list, samples: int,
                     rng: np.random.Generator) -> tuple[tuple[str, ...], np.ndarray]:
    """Per-element parameter names of the fitted parts and uniform ``1 +- tolerance``
    factors for them, shape (samples, len(names))."""
    names, tol = [], []
    for s, elements in enumerate(slots_):
        for e in elements:
            element = model.elements[e]
            for kind in "cb":
                for axis in element.axes:
                    name = f"{element.name}.{kind}_{axis}"
                    if _exists(model, name):
                        names.append(name)
                        tol.append(combo[s].tolerance)
    tol_ = np.array(tol)
    return tuple(names), 1 + tol_[None, :] * rng.uniform(-1, 1, (samples, len(tol_)))


def _exists(model: Model, name: str) -> bool:
    try:
        resolve(model, name)
    except KeyError:
        return False
    return True


def choose_parts(model: Model, space: Space, criteria: Criteria, catalogue: Catalogue,
                 uncertainty: Uncertainty | None = None, samples: int = 2000, seed: int = 0
                 ) -> CatalogueChoice:
    """The cheapest assignment of parts to slots that meets the criteria (see module doc).

    Raises
    ------
    DesignError
        The varied names do not form slots, no part lies within the bounds, or too many
        combinations.
    """
    slots_, where = slots(model, space)
    inside, excluded = _assignments(catalogue, space, len(slots_), where)
    if not inside:
        raise DesignError(f"--catalogue {catalogue.source}: no part lies within the bounds "
                          f"of {', '.join(space.names)}; widen --bounds")
    spread = any(p.tolerance > 0 for p in catalogue.parts) or uncertainty is not None
    checked, fallback = 0, None
    itself = replace(criteria, limit_margin=0.0)   # a part's margin is its tolerance
    for cost, combo, values in inside:
        modes = modes_at(space, values)
        if not all(meets(modes, itself)):
            continue
        prob = _probability(model, space, criteria, combo, values, slots_, uncertainty,
                            samples, seed) if spread else None
        if prob is None or prob.lower_bound >= TARGET_PROBABILITY:
            result = SearchResult(values, True, -1, cost, tightest(modes, criteria), 0.0, len(inside))
            return _choice(model, space, slots_, combo, result, prob, len(inside), excluded)
        fallback = fallback or (cost, combo, values, prob)
        checked += 1
        if checked >= MAX_PROBABILITY_CHECKS:
            break
    return _infeasible(model, space, criteria, slots_, inside, excluded, fallback)


def _probability(model: Model, space: Space, criteria: Criteria, combo: tuple[Part, ...],
                 values: np.ndarray, slots_: list, uncertainty: Uncertainty | None,
                 samples: int, seed: int) -> Probability:
    proposed = apply(model, space, values)
    names, factors = _tolerance_draws(proposed, combo, slots_, samples,
                                      np.random.default_rng(seed))
    if uncertainty is not None:
        names += uncertainty.names
        factors = np.hstack([factors, sample_factors(uncertainty, samples, seed + 1)])
    return factor_probability(proposed, names, factors, criteria, seed)


def _choice(model, space, slots_, combo, result, prob, n, excluded) -> CatalogueChoice:
    names = tuple(tuple(model.elements[e].name for e in elements) for elements in slots_)
    return CatalogueChoice(names, tuple(p.part for p in combo),
                           apply(model, space, result.values), result, prob, n, excluded)


def _infeasible(model, space, criteria, slots_, inside, excluded, fallback) -> CatalogueChoice:
    """No assignment qualifies: the one that comes closest (or the most probable)."""
    if fallback is not None:
        cost, combo, values, prob = fallback
        from hopperid.design.solve import Constraint

        binding = Constraint("robustness", 0, prob.lower_bound - TARGET_PROBABILITY,
                             f"robustness: the cheapest nominally clear parts are clear with "
                             f"probability {prob.probability:.3f} under their tolerance "
                             f"(lower bound {prob.lower_bound:.3f}), below {TARGET_PROBABILITY:.2f}")
        result = SearchResult(values, False, -1, cost, binding, 0.0, len(inside))
        return _choice(model, space, slots_, combo, result, prob, len(inside), excluded)
    scored = []
    for cost, combo, values in inside:
        worst = min(constraints_at(modes_at(space, values), criteria), key=lambda c: c.slack)
        scored.append((-worst.slack, cost, combo, values, worst))
    violation, cost, combo, values, worst = min(scored, key=lambda s: (s[0], s[1]))
    result = SearchResult(values, False, -1, cost, worst, float(np.expm1(max(violation, 0))),
                          len(inside))
    return _choice(model, space, slots_, combo, result, None, len(inside), excluded)
