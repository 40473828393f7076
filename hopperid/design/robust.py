"""Robust designs: the probability that a proposal is clear when the model is uncertain.

The uncertainty comes from an update's results (``hopperid update --json`` or a pipeline's
results.json: ``parameters`` / ``update.parameters`` with ``{"value", "std"}`` per name).
Each parameter with a finite std gets an independent log-normal factor
``exp(sigma z)``, ``sigma = std / value``, ``z ~ N(0, 1)``, that multiplies every number it
addresses in the proposed model (a proposed mount keeps the relative uncertainty the update
found for the mount it replaces). Correlations are not in the results and are not used.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.design.problem import Criteria, ModeSet, mode_set
from hopperid.errors import DesignError
from hopperid.model import Basis, Model, assemble, build_basis, set_parameters
from hopperid.model.criterion import clearance_slack, settle_slack

#: Required probability that a robust proposal is clear and settles.
TARGET_PROBABILITY = 0.95
#: One-sided normal quantile of the confidence bound that must reach the target.
CONFIDENCE_Z = 1.96
#: Quantile of the sampled worst violation a robust step adds to the margin.
SHORTFALL_QUANTILE = 0.975
#: Sampled models whose eigenproblems :func:`sampled_modes` solves in one stacked call.
SAMPLE_BLOCK = 250


@dataclass(frozen=True)
class Uncertainty:
    """Relative standard deviations of model parameters.

    Attributes
    ----------
    names : tuple of str
    relative_std : ndarray, shape (k,)
        ``std / value`` of each parameter [-].
    skipped : tuple of str
        Parameters without a finite std (undetermined by the update), not sampled.
    source : str
    """

    names: tuple[str, ...]
    relative_std: np.ndarray
    skipped: tuple[str, ...] = ()
    source: str = ""


@dataclass(frozen=True)
class Probability:
    """A Monte Carlo probability that a design meets the criteria.

    Attributes
    ----------
    probability : float
        Fraction of samples that are clear and settle [-].
    standard_error : float
        ``sqrt(p (1 - p) / n)`` [-].
    lower_bound : float
        ``p - 1.96 se`` (one-sided 97.5 %) [-].
    clear_probability, settle_probability : float
        The two criteria apart [-].
    samples : int
    seed : int
    """

    probability: float
    standard_error: float
    lower_bound: float
    clear_probability: float
    settle_probability: float
    samples: int
    seed: int


def _parameters(document: Mapping, path: str) -> Mapping:
    params = document.get("parameters")
    if params is None and isinstance(document.get("update"), Mapping):
        params = document["update"].get("parameters")
    if not isinstance(params, Mapping) or not params:
        raise DesignError(f"{path}: no 'parameters' (or 'update.parameters') with value and "
                          "std; pass the results.json of an update")
    return params


def uncertainty_from_results(document: Mapping, source: str = "") -> Uncertainty:
    """Read the parameter stds of an update's results document.

    Parameters
    ----------
    document : mapping
        The parsed results document.
    source : str
        Its file name, for messages.

    Raises
    ------
    DesignError
        No parameters, or an entry without a positive value.
    """
    names, rel, skipped = [], [], []
    for name, entry in _parameters(document, source or "results").items():
        if not isinstance(entry, Mapping) or "value" not in entry:
            raise DesignError(f"{source}: parameters.{name} has no 'value'")
        value, std = entry.get("value"), entry.get("std")
        if not isinstance(value, (int, float)) or not value > 0:
            raise DesignError(f"{source}: parameters.{name}.value must be > 0, got {value!r}")
        if not isinstance(std, (int, float)) or not math.isfinite(std) or std < 0:
            skipped.append(name)
            continue
        names.append(name)
        rel.append(std / value)
    return Uncertainty(tuple(names), np.array(rel, float), tuple(skipped), source)


def read_uncertainty(path: str | Path) -> Uncertainty:
    """Read an update's results file (see :func:`uncertainty_from_results`).

    Parameters
    ----------
    path : str or Path
        An update's results JSON (``hopperid update --json`` or a pipeline's results.json).
    """
    text = Path(path).read_text(encoding="utf-8")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DesignError(f"{path}: not JSON ({exc})") from None
    return uncertainty_from_results(document, str(path))


def contributions(model: Model, names: tuple[str, ...], basis: Basis | None = None
                  ) -> np.ndarray:
    """What each parameter adds to (M, B, C): ``X(model) - X(model with it set to 0)``.

    Returns
    -------
    ndarray, shape (k, 3, n, n)
    """
    basis = build_basis(model) if basis is None else basis
    lm = assemble(model, basis)
    out = []
    for name in names:
        try:
            zero = assemble(set_parameters(model, {name: 0.0}), basis)
        except KeyError as exc:
            raise DesignError(f"uncertain parameter: {exc}") from None
        out.append([lm.M - zero.M, lm.B - zero.B, lm.C - zero.C])
    return np.array(out)


def sample_factors(uncertainty: Uncertainty, samples: int, seed: int) -> np.ndarray:
    """Log-normal factors ``exp(sigma z)`` per sample and parameter, shape (samples, k)."""
    rng = np.random.default_rng(seed)
    return np.exp(uncertainty.relative_std[None, :] *
                  rng.standard_normal((samples, len(uncertainty.names))))


def sampled_modes(model: Model, names: tuple[str, ...], factors: np.ndarray
                  ) -> Iterator[ModeSet]:
    """The modes of ``model`` with each parameter ``names[j]`` scaled by ``factors[s, j]``:
    one stacked :class:`ModeSet` (arrays with a leading axis of samples) per block of at
    most :data:`SAMPLE_BLOCK` rows ``s``, each block one stacked eigenproblem."""
    basis = build_basis(model)
    lm = assemble(model, basis)
    parts = contributions(model, names, basis)
    flat = parts.reshape(len(parts), -1)
    rows = np.asarray(factors, float) - 1.0
    for start in range(0, len(rows), SAMPLE_BLOCK):
        d = np.array([np.dot(r, flat) for r in rows[start:start + SAMPLE_BLOCK]])
        d = d.reshape(-1, *parts.shape[1:])
        yield mode_set(lm.M + d[:, 0], lm.B + d[:, 1], lm.C + d[:, 2])


def violations(model: Model, names: tuple[str, ...], factors: np.ndarray,
               criteria: Criteria) -> np.ndarray:
    """Worst relative violation (log units, <= 0 when met) of clearance and of settling for
    each scaled model (see :func:`sampled_modes`), against the criterion itself (no margins).

    Returns
    -------
    ndarray, shape (samples, 2)
        Columns: clearance, settling (settling is -inf without a settling time).
    """
    c = criteria.criterion
    out = np.full((len(factors), 2), -np.inf)
    at = 0
    for modes in sampled_modes(model, names, factors):
        rows = slice(at, at + len(modes.poles))
        out[rows, 0] = np.max(-clearance_slack(modes.frequency_hz, modes.damping_ratio, c), axis=-1)
        if c.settle_s is not None:
            out[rows, 1] = np.max(-settle_slack(modes.frequency_hz, modes.damping_ratio, c),
                                  axis=-1)
        at = rows.stop
    return out


def summarize(worst: np.ndarray, seed: int) -> Probability:
    """The :class:`Probability` of a :func:`violations` array."""
    ok = worst <= 0
    both = ok.all(axis=1)
    n = len(both)
    p = float(both.mean())
    se = math.sqrt(max(p * (1 - p), 0.25 / n) / n)
    return Probability(p, se, p - CONFIDENCE_Z * se, float(ok[:, 0].mean()),
                       float(ok[:, 1].mean()), n, seed)


def factor_probability(model: Model, names: tuple[str, ...], factors: np.ndarray,
                       criteria: Criteria, seed: int = 0) -> Probability:
    """Fraction of the scaled models (see :func:`sampled_modes`) that meet ``criteria``."""
    return summarize(violations(model, names, factors, criteria), seed)


def probability(model: Model, uncertainty: Uncertainty, criteria: Criteria,
                samples: int = 2000, seed: int = 0) -> tuple[Probability, float]:
    """Monte Carlo probability that ``model`` meets ``criteria`` under ``uncertainty``.

    Parameters
    ----------
    model : Model
        The proposed model.
    uncertainty : Uncertainty
    criteria : Criteria
        Checked against the criterion itself (its margins are ignored).
    samples : int
    seed : int

    Returns
    -------
    Probability
    shortfall : float
        The 97.5 % quantile of the sampled worst violation [log units]: the extra margin
        that would make about 97.5 % of the samples meet the criteria (<= 0: enough).
    """
    factors = sample_factors(uncertainty, samples, seed)
    worst = violations(model, uncertainty.names, factors, criteria)
    return summarize(worst, seed), float(np.quantile(worst.max(axis=1), SHORTFALL_QUANTILE))
