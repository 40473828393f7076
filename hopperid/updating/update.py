"""The update orchestrator: problem -> fit -> identifiability, uncertainty, report.

:func:`update_model` runs the steps on measured FRFs (arrays); :func:`update_from_frfs`
takes :class:`hopperid.frf.FrfEstimate` objects with their references and sensor maps.
"""

from __future__ import annotations

import datetime as _dt
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from hopperid.errors import UpdateError
from hopperid.model.modes import PAPER_OPERATING_HZ, Margin
from hopperid.model.parameters import set_parameters
from hopperid.model.sensors import AccelerometerMap
from hopperid.model.spec import Model, with_provenance, write_model
from hopperid.updating.fit import FitOutcome, Iterate, fit
from hopperid.updating.free import log_bounds
from hopperid.updating.identifiability import IdentifiabilityReport, assess_identifiability
from hopperid.updating.problem import FrfTest, UpdateProblem, build_problem, \
    frf_test_from_estimate, linear_model
from hopperid.updating.report import ModeChange, compare_modes, frf_error_db, margins_of, \
    verdict
from hopperid.updating.uncertainty import Uncertainty, parameter_uncertainty


@dataclass(frozen=True)
class ParameterEstimate:
    """An updated parameter [SI unit of the parameter].

    Attributes
    ----------
    value, std, initial : float
        Updated value, its standard deviation (``inf`` if the data do not determine it)
        and the starting value.
    determined : bool
    """

    value: float
    std: float
    initial: float
    determined: bool


@dataclass(frozen=True)
class UpdateResult:
    """The outcome of a model update.

    Attributes
    ----------
    converged : bool
        False if the fit failed or diverged; then ``model`` is the nominal model.
    message : str
    parameters : Mapping of str to ParameterEstimate
    correlation : ndarray, shape (n_p, n_p)
        Parameter correlations (``nan`` for undetermined parameters).
    identifiability : IdentifiabilityReport
    uncertainty : Uncertainty
    history : tuple of Iterate
        Parameters and cost of every evaluation.
    frf_error_db_before, frf_error_db_after : Mapping of str to float
        Per test and ``"all"`` (see :mod:`hopperid.updating.report`) [dB].
    cost_initial, cost_final : float
        ``0.5 sum r^2``.
    residual_variance : float
    n_residuals : int
    modes : tuple of ModeChange
    margins : tuple of Margin
        Of the returned model to ``operating_band_hz``.
    operating_band_hz : (float, float)
    band_hz : (float, float)
        Fitted band [Hz].
    weighting : str
    model : Model
        Updated model with provenance (the nominal one if not converged).
    verdict : str
    """

    converged: bool
    message: str
    parameters: Mapping[str, ParameterEstimate]
    correlation: np.ndarray
    identifiability: IdentifiabilityReport
    uncertainty: Uncertainty
    history: tuple[Iterate, ...]
    frf_error_db_before: Mapping[str, float]
    frf_error_db_after: Mapping[str, float]
    cost_initial: float
    cost_final: float
    residual_variance: float
    n_residuals: int
    modes: tuple[ModeChange, ...]
    margins: tuple[Margin, ...]
    operating_band_hz: tuple[float, float]
    band_hz: tuple[float, float]
    weighting: str
    model: Model
    verdict: str


def _failure(problem: UpdateProblem, out: FitOutcome,
             max_residual_variance: float) -> str | None:
    """Why the fit is not to be trusted, or None."""
    if not np.all(np.isfinite(out.theta)) or not np.isfinite(out.cost):
        return "the fit diverged to non-finite values"
    if out.status <= 0:
        return f"the fit did not converge: {out.message}"
    if out.cost > out.cost_initial:
        return "the fit diverged: the cost rose above the nominal model's"
    lo, hi = log_bounds(problem.free)
    at = [p.name for p, t, a, b in zip(problem.free, out.theta, lo, hi)
          if min(t - a, b - t) < 1e-6]
    if at:
        return (f"the fit diverged: {', '.join(at)} ran to its bound; the model cannot "
                "explain the data with these free parameters")
    if out.residual_variance > max_residual_variance:
        return (f"the updated model does not explain the data: residual variance "
                f"s^2 = {out.residual_variance:.3g} > {max_residual_variance:g} (noise-"
                "normalised residuals give about 1)")
    return None


def _estimates(problem: UpdateProblem, theta: np.ndarray, unc: Uncertainty,
               ident: IdentifiabilityReport) -> dict[str, ParameterEstimate]:
    return {p.name: ParameterEstimate(float(np.exp(t)), float(s), p.initial, bool(d))
            for p, t, s, d in zip(problem.free, theta, unc.std, ident.determined)}


def _provenance_model(problem: UpdateProblem, theta: np.ndarray, logs: Sequence[str],
                      date: str | None) -> Model:
    values = dict(zip(problem.names, np.exp(theta)))
    model = set_parameters(problem.model, values)
    lo, hi = problem.band_hz
    return with_provenance(model, updated_from=", ".join(map(str, logs)) or "arrays",
                           update_band_hz=f"{lo:g}-{hi:g}",
                           update_date=date or _dt.date.today().isoformat(),
                           update_free_parameters=", ".join(problem.names),
                           update_tests=", ".join(a.name for a in problem.tests))


def _hold_unexcited(problem: UpdateProblem, theta: np.ndarray,
                    ident: IdentifiabilityReport) -> np.ndarray:
    """``theta`` with every parameter no test excites back at its starting value: the FRFs
    do not depend on it, so the fit's value is arbitrary (and would move the margins)."""
    held = {p for c in ident.undetermined if c.kind == "unexcited" and len(c.parameters) == 1
            for p in c.parameters}
    return np.where([n in held for n in problem.names], problem.theta0, theta)


def _summarize(problem: UpdateProblem, out: FitOutcome, failed: str | None,
               operating_band_hz: tuple[float, float], required_margin: float,
               logs: Sequence[str], date: str | None) -> UpdateResult:
    ident = assess_identifiability(problem, out.theta, out.frf_jacobian,
                                   out.residual_variance)
    theta = problem.theta0 if failed else _hold_unexcited(problem, out.theta, ident)
    if not failed and not np.array_equal(theta, out.theta):   # describe the held model
        ident = assess_identifiability(problem, theta, out.frf_jacobian,
                                       out.residual_variance)
    unc = parameter_uncertainty(out.theta, out.frf_jacobian, out.residual_variance,
                                out.prior_jacobian)
    model = problem.model if failed else _provenance_model(problem, theta, logs, date)
    lm = linear_model(problem, theta)
    margins = margins_of(lm, operating_band_hz, required_margin)
    before, after = frf_error_db(problem, problem.theta0), frf_error_db(problem, out.theta)
    estimates = _estimates(problem, out.theta if failed else theta, unc, ident)
    iterations = sum(it.accepted for it in out.history) - 1
    stats = {"residual_variance": out.residual_variance, "iterations": iterations,
             "error_before_db": before["all"], "error_after_db": after["all"],
             "n_residuals": out.n_residuals}
    determined = [f"{n} = {e.value:.5g} +- {e.std:.2g}" for n, e in estimates.items()
                  if e.determined]
    text = verdict(failed is None, failed or out.message.rstrip("."), stats, determined,
                   ident.statement, margins, operating_band_hz)
    return UpdateResult(failed is None, failed or out.message, MappingProxyType(estimates),
                        unc.correlation, ident, unc, out.history, MappingProxyType(before),
                        MappingProxyType(after), out.cost_initial, out.cost,
                        out.residual_variance, out.n_residuals,
                        compare_modes(problem.lm0, lm), margins,
                        tuple(operating_band_hz), problem.band_hz, problem.weighting, model,
                        text)


def update_model(model: Model, tests: Sequence[FrfTest], free: Sequence,
                 band_hz: tuple[float, float] | None = None, weighting: str = "variance",
                 regularization: float = 0.0,
                 operating_band_hz: tuple[float, float] = (PAPER_OPERATING_HZ,
                                                           PAPER_OPERATING_HZ),
                 required_margin: float = 0.15, max_evaluations: int = 100,
                 max_residual_variance: float = 100.0, on_failure: str = "flag", logs: Sequence[str] = (),
                 date: str | None = None) -> UpdateResult:
    """Update the stiffness, damping (and any named) parameters of ``model`` to FRFs.

    Parameters
    ----------
    model : Model
        Starting (nominal) model.
    tests : sequence of FrfTest
        Measured accelerometer FRFs [m/s^2 per N] with their variance, references and
        sensor maps; tests may have different frequency grids.
    free : sequence of str or mapping
        Free parameters by name, optionally with ``lower``, ``upper``, ``prior_mean``,
        ``prior_std`` [SI].
    band_hz : (float, float), optional
        Fitted band [Hz]; all lines by default.
    weighting : {"variance", "coherence"}
    regularization : float
        Tikhonov weight toward the nominal ``ln p``.
    operating_band_hz : (float, float)
        Band whose clearance of resonance is judged [Hz] (default 7.96 Hz).
    required_margin : float
        Required separation as a fraction of the nearest band edge.
    max_evaluations : int
    max_residual_variance : float
        A fit whose residual variance ``s^2`` exceeds this is a failure: the model cannot
        explain the data to anything like the noise (1 for a perfect model).
    on_failure : {"flag", "raise"}
        A failed or diverged fit returns a result with ``converged=False`` and the nominal
        model (and a warning), or raises :class:`UpdateError`.
    logs : sequence of str
        Names of the logs behind the tests (for the provenance).
    date : str, optional
        ISO date for the provenance (today by default).
    """
    if on_failure not in ("flag", "raise"):
        raise UpdateError(f"{on_failure=} must be 'flag' or 'raise'")
    problem = build_problem(model, tests, free, band_hz, weighting, regularization)
    out = fit(problem, max_evaluations)
    failed = _failure(problem, out, max_residual_variance)
    if failed and on_failure == "raise":
        raise UpdateError(f"{failed}; the nominal model is kept")
    if failed:
        warnings.warn(f"model update: {failed}; the nominal model is kept", stacklevel=2)
    return _summarize(problem, out, failed, operating_band_hz, required_margin, logs, date)


def update_from_frfs(model: Model, estimates: Mapping[str, object],
                     inputs: Mapping[str, np.ndarray], sensors: Mapping[str, AccelerometerMap]
                     | AccelerometerMap, free: Sequence, **options) -> UpdateResult:
    """:func:`update_model` on :class:`hopperid.frf.FrfEstimate` objects.

    Parameters
    ----------
    model : Model
    estimates : mapping of test name to FrfEstimate
        Accelerometer FRFs [m/s^2 per N], ``H[channel, reference, frequency]``.
    inputs : mapping of test name to ndarray, shape (n, n_ref)
        Generalized-force vectors of each test's references (e.g.
        :func:`hopperid.model.excitation_vector` for the magnet,
        :func:`hopperid.model.generalized_force` for a hammer).
    sensors : AccelerometerMap or mapping of test name to one
        Channel maps (one for all tests, or per test).
    free : sequence
    **options
        Passed to :func:`update_model` (``band_hz``, ``weighting``, ``logs`` ...).
    """
    missing = [n for n in estimates if n not in inputs]
    if missing:
        raise UpdateError(f"no inputs (generalized-force vectors) for test(s) "
                          f"{', '.join(missing)}")
    maps = sensors if isinstance(sensors, Mapping) else {n: sensors for n in estimates}
    tests = [frf_test_from_estimate(n, e, inputs[n], maps[n]) for n, e in estimates.items()]
    return update_model(model, tests, free, **options)


def write_updated_model(result: UpdateResult, path: str | Path) -> None:
    """Write the result's model (with its provenance) to a model file."""
    write_model(result.model, path)


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def result_json(result: UpdateResult) -> dict:
    """The ``hopperid update --json`` document of a result (JSON-ready; ``null`` std for an
    undetermined parameter)."""
    ident = result.identifiability
    return {
        "converged": result.converged, "message": result.message,
        "parameters": {n: {"value": e.value, "std": _finite(e.std), "initial": e.initial,
                           "determined": e.determined}
                       for n, e in result.parameters.items()},
        "identifiability": {
            "statement": ident.statement,
            "undetermined": [{"label": c.label, "parameters": list(c.parameters),
                              "coefficients": list(c.coefficients), "kind": c.kind,
                              "relative_std": _finite(c.relative_std), "reason": c.reason,
                              "remedy": c.remedy} for c in ident.undetermined],
            "criterion": {"rtol": ident.rtol, "max_relative_std": ident.max_relative_std}},
        "frf_error_db": {"before": dict(result.frf_error_db_before),
                         "after": dict(result.frf_error_db_after)},
        "modes": [{"index": m.index, "frequency_before_hz": m.frequency_before_hz,
                   "frequency_hz": m.frequency_after_hz, "damping_before": m.damping_before,
                   "damping_ratio": m.damping_after, "mac": m.mac, "clear": g.clear,
                   "margin_hz": g.margin_hz, "statement": g.statement}
                  for m, g in zip(result.modes, result.margins)],
        "history": [{"evaluation": it.evaluation, "cost": it.cost, "accepted": it.accepted,
                     "parameters": dict(it.parameters)} for it in result.history],
        "verdict": result.verdict,
    }
