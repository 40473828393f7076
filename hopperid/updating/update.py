"""The update orchestrator: problem -> fit -> identifiability, uncertainty, report.

:func:`update_model` runs the steps on measured FRFs (arrays); :func:`update_from_frfs`
takes :class:`hopperid.frf.FrfEstimate` objects with their references and sensor maps.
"""

from __future__ import annotations

import datetime as _dt
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from hopperid.errors import UpdateError
from hopperid.formatting import format_uncertain, parameter_unit
from hopperid.model.modes import Margin
from hopperid.model.parameters import set_parameters
from hopperid.model.sensors import AccelerometerMap
from hopperid.model.spec import Model, with_provenance, write_model
from hopperid.updating.fit import FitOutcome, Iterate
from hopperid.updating.free import log_bounds
from hopperid.updating import reconcile as rc
from hopperid.updating.diagnosis import Diagnosis, diagnose
from hopperid.updating.nuisance import NuisanceLayout
from hopperid.updating.identifiability import IdentifiabilityReport, assess_identifiability
from hopperid.updating.problem import FrfTest, UpdateProblem, build_problem, \
    frf_residuals, frf_test_from_estimate, linear_model
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.report import ModeChange, compare_modes, frf_error_db, margins_of, \
    verdict
from hopperid.updating.uncertainty import CLUSTER_HZ, Uncertainty, cluster_ids, \
    sandwich_uncertainty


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
    status : {"reconciled", "model-incomplete", "best-effort", "failed"}
        ``"reconciled"``: the data are explained within the noise with every measurement
        error within its calibration; ``"model-incomplete"``: a parameter left fixed (a mass
        or inertia the model lacks, a fixed stiffness, one member of a free group) explains
        what the free ones cannot (``diagnosis``; the stds include it); ``"best-effort"``:
        the best reconciled model, although the model does not explain the data to within
        the noise (see ``misfit``); ``"failed"`` only for errors.
    measurement : Mapping of str to float
        Estimated nuisance terms: ``gain.<channel>`` (true over declared sensitivity) and
        ``delay_ms.<sensor>``, with their std in ``measurement_std``.
    measurement_std : Mapping of str to float
    flagged_channels : tuple of str
        Sensor faults: channels left out as reading a constant factor beyond their
        calibration or a flipped sign (``Exclusion.kind``).
    exclusions : tuple of Exclusion
        Channels and bands left out, with the reason.
    discrepancy : tuple of Discrepancy
        Per test and channel: noise-variance scale and relative error floor.
    misfit : str
        How far off the model is and where.
    diagnosis : Diagnosis
        The parameters left fixed, refitted to find what the model lacks
        (:mod:`hopperid.updating.diagnosis`).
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
    status: str = "reconciled"
    measurement: Mapping[str, float] = field(default_factory=dict)
    measurement_std: Mapping[str, float] = field(default_factory=dict)
    flagged_channels: tuple[str, ...] = ()
    exclusions: tuple = ()
    discrepancy: tuple = ()
    misfit: str = ""
    diagnosis: Diagnosis = Diagnosis(())


def _failure(problem: UpdateProblem, out: FitOutcome) -> str | None:
    """Why the fit is an error (no model can be returned), or None."""
    if not np.all(np.isfinite(out.theta)) or not np.isfinite(out.cost):
        return "the fit diverged to non-finite values"
    if out.status <= 0 and out.cost >= out.cost_initial:
        return f"the fit did not converge: {out.message}"
    return None


def _off_how_far(problem: UpdateProblem, out: FitOutcome, noise_s2: float,
                 max_residual_variance: float) -> str | None:
    """Why the model is only the best reconciled one, or None when it explains the data."""
    lo, hi = log_bounds(problem.free)
    n_p = len(problem.free)
    at = [p.name for p, t, a, b in zip(problem.free, out.theta[:n_p], lo, hi)
          if min(t - a, b - t) < 1e-6]
    if at:
        return (f"{', '.join(at)} ran to its bound: the model cannot explain the data with "
                "these free parameters")
    if out.status <= 0:
        return f"the fit stopped before converging ({out.message})"
    if noise_s2 > max_residual_variance:
        return (f"the model does not explain the data to within the noise: residual variance "
                f"s^2 = {noise_s2:.3g} > {max_residual_variance:g} on the lines kept (1 for a "
                "perfect model); the standard deviations include this misfit")
    return None


def _estimates(problem: UpdateProblem, theta: np.ndarray, unc: Uncertainty,
               ident: IdentifiabilityReport, diag: Diagnosis,
               noise_variance: float) -> dict[str, ParameterEstimate]:
    theta = theta[:len(problem.free)]
    return {p.name: ParameterEstimate(float(np.exp(t)),
                                      diag.widened_std(p.name, float(s), noise_variance),
                                      p.initial, bool(d))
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


def accepted_iterations(history: Sequence[Iterate]) -> int:
    """Iterations of a fit: accepted steps after the starting point."""
    return max(sum(it.accepted for it in history) - 1, 0)


def _hold_unexcited(problem: UpdateProblem, theta: np.ndarray,
                    ident: IdentifiabilityReport) -> np.ndarray:
    """``theta`` with every parameter no test excites back at its starting value: the FRFs
    do not depend on it, so the fit's value is arbitrary (and would move the margins)."""
    held = {p for c in ident.undetermined if c.kind == "unexcited" and len(c.parameters) == 1
            for p in c.parameters}
    return np.where([n in held for n in problem.names], problem.theta0[:len(problem.names)], theta)


def _structural_jacobian(problem: UpdateProblem, out: FitOutcome) -> np.ndarray:
    """A square root ``R`` (``R^T R = J^T J``, same singular values and vectors as ``J``)
    of the parameters' FRF information with the nuisance terms profiled out."""
    n_p = len(problem.free)
    j = out.frf_jacobian
    info = j.T @ j
    if problem.n_nuisance:
        pn = out.prior_jacobian[:, n_p:] if len(out.prior_jacobian) else np.zeros((0, j.shape[1] - n_p))
        nn = info[n_p:, n_p:] + pn.T @ pn
        info = info[:n_p, :n_p] - info[:n_p, n_p:] @ np.linalg.solve(nn, info[n_p:, :n_p])
    evals, evecs = np.linalg.eigh(0.5 * (info + info.T))
    return np.sqrt(np.clip(evals, 0, None))[:, None] * evecs.T


def _structural(full: Uncertainty, n_p: int) -> Uncertainty:
    """The parameters' block of a joint (parameters + nuisance) uncertainty."""
    cov = full.covariance_log[:n_p, :n_p]
    rel = full.relative_std[:n_p]
    corr = full.correlation[:n_p, :n_p]
    return Uncertainty(full.std[:n_p], rel, corr, cov, full.method)


def _measurement(problem: UpdateProblem, theta: np.ndarray, cov: np.ndarray | None,
                 far: float) -> tuple[dict, dict, tuple[str, ...]]:
    lay: NuisanceLayout | None = problem.nuisance
    if lay is None:
        return {}, {}, ()
    n_p, n_c = len(problem.free), len(lay.channels)
    x = theta[n_p:]
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov is not None else np.full(x.size, np.nan)
    values = {n: float(np.exp(v)) if n.startswith("gain.") else float(v)
              for n, v in zip(lay.names(), x)}
    stds = {n: float(np.exp(v) * e) if n.startswith("gain.") else float(e)
            for n, v, e in zip(lay.names(), x, std)}
    flagged = tuple(c for c, a, tol in zip(lay.channels, x[:n_c], lay.gain_std)
                    if abs(a) > max(far, 3 * tol) + 1e-9)
    return values, stds, flagged


def _misfit_text(rec: rc.Reconciled, off: str | None) -> str:
    parts = [f"noise-normalised residual variance s^2 = {rec.noise_variance:.3g} on the lines kept"]
    worst = sorted(rec.discrepancy, key=lambda d: -d.relative_floor)[:3]
    floors = [f"{d.channel} in {d.test.split(':')[-1]}: {100 * d.relative_floor:.1f} %"
              for d in worst if d.relative_floor > 0.005]
    if floors:
        parts.append("largest relative error floors " + ", ".join(floors))
    for e in rec.exclusions:
        parts.append(f"left out {e.label}: {e.reason}")
    return ("; ".join(parts) + ".") + (f" Best reconciled model only: {off}." if off else "")


def _status(failed: str | None, off: str | None, diag: Diagnosis) -> str:
    if failed:
        return "failed"
    return "model-incomplete" if diag.incomplete else ("best-effort" if off else "reconciled")


def _summarize(problem: UpdateProblem, rec: rc.Reconciled, failed: str | None,
               off: str | None, diag: Diagnosis, operating_band_hz: tuple[float, float],
               required_margin: float, logs: Sequence[str], date: str | None,
               flag_gain: float) -> UpdateResult:
    out = rec.outcome
    n_p = len(problem.free)
    root = _structural_jacobian(rec.problem, out)
    ident = assess_identifiability(rec.problem, out.theta[:n_p], root, out.residual_variance)
    theta = problem.theta0 if failed else out.theta
    if not failed:
        held = _hold_unexcited(problem, out.theta[:n_p], ident)
        if not np.array_equal(held, out.theta[:n_p]):   # describe the held model
            theta = np.concatenate([held, out.theta[n_p:]])
            ident = assess_identifiability(rec.problem, held, root, out.residual_variance)
    r, _ = frf_residuals(rec.problem, out.theta, jacobian=False)
    full = sandwich_uncertainty(out.theta, out.frf_jacobian, r, cluster_ids(rec.problem, CLUSTER_HZ),
                                len(out.theta), out.prior_jacobian)
    unc = _structural(full, n_p)
    model = problem.model if failed else _provenance_model(problem, theta[:n_p], logs, date)
    lm = linear_model(problem, theta)
    margins = margins_of(lm, operating_band_hz, required_margin)
    before, after = frf_error_db(problem, problem.theta0), frf_error_db(rec.problem, out.theta)
    estimates = _estimates(problem, theta[:n_p], unc, ident, diag, rec.noise_variance)
    stats = {"residual_variance": rec.noise_variance,
             "iterations": accepted_iterations(out.history),
             "error_before_db": before["all"], "error_after_db": after["all"],
             "n_residuals": out.n_residuals}
    determined = [f"{n} = {format_uncertain(e.value, e.std, parameter_unit(n))}"
                  for n, e in estimates.items() if e.determined]
    values, stds, flagged = _measurement(problem, out.theta,
                                         full.covariance_log[n_p:, n_p:], flag_gain)
    flagged = tuple(dict.fromkeys([*flagged, *(e.channel for e in rec.exclusions
                                               if e.sensor_fault)]))
    status = _status(failed, off, diag)
    misfit = _misfit_text(rec, off)
    if diag.incomplete or (off and diag.candidates):
        misfit += " " + diag.statement
    text = verdict(failed is None, failed or out.message.rstrip("."), stats, determined,
                   ident.statement, margins, operating_band_hz)
    if not failed:
        text = (("MODEL INCOMPLETE (the data show what the model lacks). " if diag.incomplete
                 else "BEST RECONCILED MODEL (not a full explanation of the data). " if off
                 else "")
                + text + " " + misfit)
        if flagged:
            text += (f" Sensor fault(s): {', '.join(flagged)} read far from their declared "
                     "sensitivity or with a flipped sign (left out; see the exclusions).")
    return UpdateResult(failed is None, failed or out.message, MappingProxyType(estimates),
                        unc.correlation, ident, unc, out.history, MappingProxyType(before),
                        MappingProxyType(after), out.cost_initial, out.cost,
                        rec.noise_variance, out.n_residuals,
                        compare_modes(problem.lm0, lm), margins,
                        tuple(operating_band_hz), problem.band_hz, problem.weighting, model,
                        text, status, MappingProxyType(values), MappingProxyType(stds), flagged,
                        rec.exclusions, rec.discrepancy, misfit, diag)


def update_model(model: Model, tests: Sequence[FrfTest], free: Sequence,
                 fit: FitOptions = FitOptions(), reconcile: ReconcileOptions = ReconcileOptions(),
                 margins: MarginOptions = MarginOptions(), *, tolerances=None,
                 logs: Sequence[str] = (), date: str | None = None) -> UpdateResult:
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
    fit : FitOptions
        Band [Hz], weighting, regularization, evaluations and what a failed fit does.
    reconcile : ReconcileOptions
        Gross-error detection, the user's exclusions, the gain flag and the residual
        variance above which the result is only the best reconciled model.
    margins : MarginOptions
        Operating band [Hz] and required margin of the result's resonance margins.
    tolerances : mapping of sensor name to Tolerance, True or None
        Estimate channel gains and sensor delays (:mod:`hopperid.updating.nuisance`) with
        these prior tolerances (True: defaults); None: the channels are exact.
    logs : sequence of str
        Names of the logs behind the tests (for the provenance).
    date : str, optional
        ISO date for the provenance (today by default).
    """
    problem = build_problem(model, tests, free, fit.band_hz, fit.weighting, fit.regularization,
                            tolerances=tolerances)
    rec = rc.reconcile(problem, fit.max_evaluations, reconcile.exclusions,
                       reconcile.gross_errors)
    failed = _failure(problem, rec.outcome)
    if failed and fit.on_failure == "raise":
        raise UpdateError(f"{failed}; the nominal model is kept")
    if failed:
        warnings.warn(f"model update: {failed}; the nominal model is kept", stacklevel=2)
    off = None if failed else _off_how_far(problem, rec.outcome, rec.noise_variance,
                                           reconcile.max_residual_variance)
    diag = (Diagnosis(()) if failed or not reconcile.diagnose
            else diagnose(rec.problem, rc.without(problem, rc.excluded_mask(problem, rec.exclusions)),
                          rec.outcome.theta))
    return _summarize(problem, rec, failed, off, diag, margins.operating_band_hz,
                      margins.required_margin, logs, date, reconcile.flag_gain)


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
        Passed to :func:`update_model` (``fit``, ``reconcile``, ``margins``,
        ``tolerances``, ``logs``, ``date``).
    """
    missing = [n for n in estimates if n not in inputs]
    if missing:
        raise UpdateError(f"no inputs (generalized-force vectors) for test(s) "
                          f"{', '.join(missing)}")
    maps = sensors if isinstance(sensors, Mapping) else {n: sensors for n in estimates}
    tests = [frf_test_from_estimate(n, e, inputs[n], maps[n]) for n, e in estimates.items()]
    return update_model(model, tests, free, **options)


def write_updated_model(result: UpdateResult, path: str | Path) -> None:
    """Write the result's model (with its provenance) to a model file.

    Parameters
    ----------
    result : UpdateResult
        An update's result (its model and provenance).
    path : str or Path
        The model file to write (TOML).
    """
    write_model(result.model, path)


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def result_json(result: UpdateResult) -> dict:
    """The ``hopperid update --json`` document of a result (JSON-ready; ``null`` std for an
    undetermined parameter).

    Parameters
    ----------
    result : UpdateResult
        An update's result.
    """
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
        "modes": [{"index": m.index, "mode_before": m.index_before, "frequency_before_hz": m.frequency_before_hz,
                   "frequency_hz": m.frequency_after_hz, "damping_before": m.damping_before,
                   "damping_ratio": m.damping_after, "mac": m.mac, "clear": g.clear,
                   "margin_hz": g.margin_hz, "statement": g.statement}
                  for m, g in zip(result.modes, result.margins)],
        "history": [{"evaluation": it.evaluation, "cost": it.cost, "accepted": it.accepted,
                     "parameters": dict(it.parameters)} for it in result.history],
        "verdict": result.verdict,
        "status": result.status,
        "misfit": result.misfit,
        "measurement_errors": {n: {"value": v, "std": _finite(result.measurement_std[n])}
                               for n, v in result.measurement.items()},
        "flagged_channels": list(result.flagged_channels),
        "exclusions": [{"test": e.test, "channel": e.channel, "band_hz": [e.band_hz[0], _finite(e.band_hz[1])],
                        "reason": e.reason, "peak_hz": _finite(e.peak_hz), "kind": e.kind,
                        "factor": _finite(e.factor)} for e in result.exclusions],
        "model_form": {"incomplete": result.diagnosis.incomplete,
                       "statement": result.diagnosis.statement,
                       "candidates": [{"parameter": c.name, "model_value": c.model_value,
                                       "value": c.value, "std": _finite(c.std),
                                       "cost_removed": c.cost_removed, "z": c.z,
                                       "significant": c.significant}
                                      for c in result.diagnosis.candidates]},
        "discrepancy": [{"test": d.test, "channel": d.channel, "noise_scale": d.noise_scale,
                         "relative_floor": d.relative_floor} for d in result.discrepancy],
    }
