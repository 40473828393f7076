"""Model updating: FRF-based least squares of the Lagrangian model's parameters.

Data flow: measured accelerometer FRFs (:class:`FrfTest`, or ``FrfEstimate`` objects via
:func:`update_from_frfs`) + free parameters by name -> :func:`build_problem` (the weighted
objective and its analytic Jacobian) -> :func:`fit` (Levenberg-Marquardt on ``ln p``) ->
:func:`assess_identifiability`, :func:`parameter_uncertainty`, report -> a frozen
:class:`UpdateResult` with the updated model. :func:`update_model` runs it all; its options
are grouped in :class:`FitOptions`, :class:`ReconcileOptions` and :class:`MarginOptions`.
"""

from hopperid.updating.fit import FitOutcome, Iterate, fit
from hopperid.updating.free import FreeParameter, free_parameters
from hopperid.updating.identifiability import Combination, IdentifiabilityReport, \
    assess_identifiability
from hopperid.updating.problem import FrfTest, UpdateProblem, build_problem, \
    frf_residuals, frf_test_from_estimate, residuals
from hopperid.updating.report import ModeChange, frf_error_db
from hopperid.updating.settings import FitOptions, MarginOptions, ReconcileOptions
from hopperid.updating.uncertainty import Uncertainty, parameter_uncertainty
from hopperid.updating.update import ParameterEstimate, UpdateResult, result_json, \
    update_from_frfs, \
    update_model, write_updated_model

__all__ = [
    "Combination", "FitOptions", "FitOutcome", "FreeParameter", "FrfTest", "IdentifiabilityReport",
    "Iterate", "MarginOptions", "ModeChange", "ParameterEstimate", "ReconcileOptions", "Uncertainty", "UpdateProblem",
    "UpdateResult", "assess_identifiability", "build_problem", "fit", "free_parameters",
    "frf_error_db", "frf_residuals", "frf_test_from_estimate", "parameter_uncertainty",
    "residuals", "result_json", "update_from_frfs", "update_model", "write_updated_model",
]
