"""Model-form diagnosis: what the model lacks when its free parameters cannot explain the data.

A real hopper differs from its model in form: it carries fertilizer, its rod is heavier,
a panel under a sensor resonates. The free stiffness and damping then bend to fit what
they cannot explain, and their standard deviations, computed as if the model were right,
are far too small. After the fit, each parameter that is not free is a candidate
(:func:`candidates`): a body's mass and principal inertias (``hopper.m``, ``rod.m``,
``fill.m``, ``hopper.J_yy``, ...: what the model may lack), a stiffness or damping left
fixed, a member of a free group (one support unlike the others). The candidates are
screened by the first-order drop of ``sum r^2`` when each is freed (its Jacobian column
projected off the free ones) and the ``top`` of them are *refitted* one at a time, freed
with the free parameters and the measurement errors: a candidate
is **significant** when its refitted value departs from the model's by more than
``MIN_CHANGE`` (relative) and either by more than ``Z_MODEL`` of its jackknife standard
deviation (:func:`hopperid.updating.uncertainty.sandwich_uncertainty`, which holds
correlated and misfit errors) or, where the model misses the data by far (noise-normalised
residual variance ``s^2 > S2_FAR``), the refit removes more than ``SHARE_FAR`` of the misfit
beyond the noise (``s^2 - 1``). The candidates are ranked by the share they remove.

A significant candidate means the model, with these free parameters, is incomplete: the
result says so (status ``"model-incomplete"``), names it with its refitted value, and
widens every free parameter's standard deviation by how far that parameter moves when the
candidate is freed (the model-form part of its uncertainty: ``std^2 + shift^2``, the
largest shift over the significant candidates). Where the model misses the data by far
(``s^2 > S2_FAR``, whatever the candidates), every standard deviation is at least
``sqrt(s^2)`` times the one the fit gives (:meth:`Diagnosis.widened_std`). The coverage of
these standard deviations against the truth under model-form error is measured in
``benchmarks/bench_coverage.py --model-form`` and ``tests/updating/test_model_form.py``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from hopperid.formatting import format_uncertain, parameter_unit
from hopperid.model.parameters import get_parameter, set_parameters
from hopperid.updating.free import DEFAULT_BOUND_FACTOR
from hopperid.updating.normal import normal_equations
from hopperid.updating.problem import UpdateProblem, frf_residuals, reparametrized
from hopperid.updating.reconcile import noise_variance
from hopperid.updating.uncertainty import CLUSTER_HZ, cluster_ids, sandwich_uncertainty

#: Inertial attributes of a body that are candidates (products of inertia are left out).
INERTIAL = ("m", "J_xx", "J_yy", "J_zz")
#: A refitted candidate is significant when it changes by more than MIN_CHANGE (relative)
#: and either departs by more than Z_MODEL of its standard deviation, or, where the model
#: misses the data by far (s^2 > S2_FAR), removes more than SHARE_FAR of the misfit.
Z_MODEL = 4.0
MIN_CHANGE = 0.02
S2_FAR = 4.0
SHARE_FAR = 0.25
#: Candidates refitted (the best by the first-order screen).
TOP = 3
#: Evaluations of each refit (it starts at the fit).
REFIT_EVALUATIONS = 25
#: A candidate is refitted only when its first-order drop of ``sum r^2`` exceeds this
#: (``Z_MODEL^2``: under a right model the drop is about chi-square with 1 degree of
#: freedom; the refit and its jackknife then decide).
SCREEN_CHI2 = Z_MODEL ** 2


@dataclass(frozen=True)
class MissingParameter:
    """A parameter that the fit did not free, refitted.

    Attributes
    ----------
    name : str
        The parameter (``"rod.m"``).
    model_value : float
        Its value in the fitted model [SI] (the model's, or for a member of a free group,
        the group's fitted value).
    value, std : float
        Refitted value and its jackknife standard deviation [SI].
    cost_removed : float
        Share of the misfit beyond the noise that freeing it removes (0-1): of
        ``s^2 - 1``, the noise-normalised residual variance on the lines kept less the
        noise's.
    z : float
        ``|ln(value / model_value)|`` over its relative standard deviation.
    shifts : Mapping of str to float
        How far each free parameter moves when it is freed [SI].
    significant : bool
        See the module docstring.
    """

    name: str
    model_value: float
    value: float
    std: float
    cost_removed: float
    z: float
    shifts: Mapping[str, float]
    significant: bool

    @property
    def statement(self) -> str:
        """``"rod.m = 0.1197 +- 0.0004 kg (model 0.1068 kg, +12.1 %) removes 88 % of the
        misfit"``."""
        unit = parameter_unit(self.name)
        change = 100 * (self.value / self.model_value - 1)
        return (f"{self.name} = {format_uncertain(self.value, self.std, unit)} (model "
                f"{self.model_value:.4g} {unit}, {change:+.1f} %) removes "
                f"{100 * self.cost_removed:.0f} % of the misfit")


@dataclass(frozen=True)
class Diagnosis:
    """What the model lacks, if anything.

    Attributes
    ----------
    candidates : tuple of MissingParameter
        Refitted candidates, the most misfit removed first.
    """

    candidates: tuple[MissingParameter, ...]

    @property
    def missing(self) -> tuple[MissingParameter, ...]:
        """The significant candidates."""
        return tuple(c for c in self.candidates if c.significant)

    @property
    def incomplete(self) -> bool:
        """The model lacks something the data show."""
        return bool(self.missing)

    def widened_std(self, name: str, std: float, noise_variance: float) -> float:
        """``std`` [SI] of free parameter ``name`` widened by the model-form error: by its
        largest shift over the significant candidates (``hypot``), and, where the model
        misses the data by far (``noise_variance`` ``s^2 > S2_FAR``), to at least
        ``std sqrt(s^2)`` (the misfit's scale, as a Birge ratio: what the residuals say the
        errors are, not what the noise alone would make them)."""
        shifts = [abs(c.shifts.get(name, 0.0)) for c in self.missing]
        out = float(np.hypot(std, max(shifts))) if shifts else std
        return max(out, std * float(np.sqrt(noise_variance))) if noise_variance > S2_FAR else out

    @property
    def listing(self) -> str:
        """The refitted candidates, the most misfit removed first ('' if none)."""
        return "; ".join(c.statement + (" (significant)" if c.significant else "")
                         for c in self.candidates)

    @property
    def statement(self) -> str:
        """The plain-language diagnosis ('' when nothing was refitted)."""
        if not self.candidates:
            return ""
        if not self.incomplete:
            return ("No parameter left fixed explains the misfit significantly; refitted one "
                    f"at a time: {self.listing}.")
        best = self.candidates[0]
        return (f"The model is incomplete: with these free parameters it cannot explain "
                f"the data. Refitted one at a time, freeing {self.listing}. Update again with "
                f"{best.name} free, or add what is missing to the model (a fertilizer load: "
                "a body with inertia_per_kg_m2 and its mass free). The standard deviations "
                "include how far each parameter moves when "
                f"{' or '.join(c.name for c in self.missing)} is freed.")


def candidates(problem: UpdateProblem) -> list[str]:
    """The parameters that are not free and could be: masses and principal inertias of the
    bodies, stiffness and damping of groups with no free member, and members of free
    groups (freeing one splits its group: a single soft support)."""
    from hopperid.model.parameters import parameter_names, resolve

    def key(name):
        return {(t.kind, t.index, t.attr, t.axis) for t in resolve(problem.model, name)}

    taken = set().union(*(key(n) for n in problem.names))
    out = []
    for name in parameter_names(problem.model):
        attr = name.rpartition(".")[2]
        if name in problem.names or (attr.startswith("J_") and attr not in INERTIAL):
            continue
        targets = key(name)
        if len(targets) == 1 or not targets & taken:
            out.append(name)
    return out


def _screen(problem: UpdateProblem, theta: np.ndarray, names: Sequence[str],
            top: int) -> list[str]:
    """The ``top`` candidates by the first-order cost drop of freeing each, from the normal
    equations of the free parameters, the candidates and the measurement errors
    (:func:`first_order_gains`; the tall Jacobian is never formed)."""
    n_p = len(problem.free)
    fitted = set_parameters(problem.model, dict(zip(problem.names, np.exp(theta[:n_p]))))
    cand = reparametrized(problem, fitted, [*problem.names, *names])
    _, a, b = normal_equations(cand, np.concatenate([cand.theta0[:n_p + len(names)],
                                                     theta[n_p:]]))
    gain = first_order_gains(a, b, np.arange(n_p, n_p + len(names)))
    return [names[k] for k in np.argsort(-gain)[:top] if gain[k] > SCREEN_CHI2]


#: Eigenvalues of the equilibrated ``J^T J`` of the other columns below this share of the
#: largest are undetermined directions (scaled singular values below 1e-6: far below what
#: rounding leaves of ``J^T J``, far above its rounding; the update's problems have their
#: determined ones above 0.3 and their degenerate ones, such as supports the tests cannot
#: tell apart, below 1e-15).
GAIN_RCOND2 = 1e-12
#: A column whose share off the others' span (``e^T P e / e^T e``) is below this adds no
#: direction: its first-order drop is 0 (the ratio of two rounding errors otherwise).
GAIN_SPAN = 1e-10


def first_order_gains(a: np.ndarray, b: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The first-order drop of ``sum r^2`` when each of ``columns`` is freed alone.

    ``(e^T P r)^2 / (e^T P e)`` with ``e`` the column of the Jacobian ``J`` and ``P`` the
    projection off the other columns' span, from the normal equations alone (the columns
    equilibrated; the other columns' pseudo-inverse in their determined subspace, as a
    least-squares solve on the tall ``J`` takes it).

    Parameters
    ----------
    a : ndarray, shape (n, n)
        ``J^T J``.
    b : ndarray, shape (n,)
        ``J^T r``.
    columns : ndarray of int
        The candidates' columns; every other column is kept.

    Returns
    -------
    ndarray, shape (len(columns),)
        The drop of each [same units as ``r^2``]; 0 for a column in the others' span.
    """
    base = np.setdiff1d(np.arange(len(a)), columns)
    d = np.sqrt(np.maximum(np.diag(a), np.finfo(float).tiny))
    scaled, bs = a / np.outer(d, d), b / d
    evals, evecs = np.linalg.eigh(scaled[np.ix_(base, base)])
    keep = evals > GAIN_RCOND2 * max(evals.max(initial=0.0), np.finfo(float).tiny)
    w = evecs[:, keep] / np.sqrt(evals[keep])          # pinv(A_bb) = w w^T
    pe, pr = w.T @ scaled[np.ix_(base, columns)], w.T @ bs[base]
    off = np.diag(scaled)[columns] - np.sum(pe ** 2, axis=0)     # e^T P e / e^T e
    along = bs[columns] - pe.T @ pr                              # e^T P r / |e|
    return np.where(off > GAIN_SPAN, along ** 2 / np.maximum(off, GAIN_SPAN), 0.0)


def _refit(problem: UpdateProblem, plain: UpdateProblem, theta: np.ndarray, before: float,
           name: str, max_evaluations: int) -> MissingParameter:
    """Free ``name`` with the free parameters and the measurement errors, from the fit;
    ``before`` is ``s^2`` of the fit on ``plain``."""
    from hopperid.updating.fit import fit

    n_p = len(problem.free)
    fitted = set_parameters(problem.model, dict(zip(problem.names, np.exp(theta[:n_p]))))
    wider = reparametrized(problem, fitted, [*problem.names, name])
    start = np.concatenate([wider.theta0[:n_p + 1], theta[n_p:]])
    out = fit(wider, max_evaluations, theta_start=start)
    r, _ = frf_residuals(wider, out.theta, jacobian=False)
    after = noise_variance(replace(wider, tests=plain.tests), out.theta)
    unc = sandwich_uncertainty(out.theta, out.frf_jacobian, r,
                               cluster_ids(wider, CLUSTER_HZ), n_p + 1, out.prior_jacobian)
    model_value = get_parameter(fitted, name)   # a member of a free group: the group's fit
    value = float(np.exp(out.theta[n_p]))
    change = abs(np.log(value / model_value))
    z = change / max(float(unc.relative_std[n_p]), 1e-300)
    shifts = {p: float(np.exp(out.theta[k]) - np.exp(theta[k]))
              for k, p in enumerate(problem.names)}
    removed = float(np.clip((before - after) / max(before - 1.0, before - after, 1e-12), 0, 1))
    significant = change > MIN_CHANGE and (z > Z_MODEL or (before > S2_FAR
                                                         and removed > SHARE_FAR))
    return MissingParameter(name, model_value, value, float(unc.std[n_p]), removed, float(z),
                            MappingProxyType(shifts), bool(significant))


def diagnose(problem: UpdateProblem, plain: UpdateProblem, theta: np.ndarray,
             top: int = TOP, max_evaluations: int = REFIT_EVALUATIONS) -> Diagnosis:
    """Refit the parameters left fixed that the model may need free (module docstring).

    Parameters
    ----------
    problem : UpdateProblem
        The problem the final fit minimised (reweighted, exclusions at weight 0).
    plain : UpdateProblem
        The same under the noise weights alone (exclusions at weight 0): the misfit is
        measured there.
    theta : ndarray
        The fit: ``ln p`` of the free parameters, then the measurement errors.
    top : int
        Candidates refitted, the best of the first-order screen.
    max_evaluations : int
        Evaluations of each refit.
    """
    names = candidates(problem)
    if not names:
        return Diagnosis(())
    before = noise_variance(plain, theta)
    found = [_refit(problem, plain, theta, before, n, max_evaluations)
             for n in _screen(problem, theta, names, top)]
    # a refit the data cannot bound (it runs off to a bound, no finite std) tells nothing
    reach = np.log(DEFAULT_BOUND_FACTOR) - 1e-6
    found = [c for c in found if np.isfinite(c.std) and c.std > 0
             and abs(np.log(c.value / c.model_value)) < reach]
    return Diagnosis(tuple(sorted(found, key=lambda c: -c.cost_removed)))
