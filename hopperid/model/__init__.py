"""The Lagrangian model of the hopper (the paper's 7-DOF ``M q'' + B q' + C q = Q``).

Data flow: :func:`read_model` (model file) -> :func:`assemble` (M, B, C by Lagrange's
equations) -> :func:`modal_analysis`, :func:`frf`, :func:`simulate`.
"""

from hopperid.model.kinematics import Chain, body_transforms, build_chain, point_jacobian
from hopperid.model.lagrange import Basis, LinearModel, assemble, build_basis, \
    generalized_force, parameter_derivative
from hopperid.model.modes import PAPER_OPERATING_HZ, Margin, Modes, modal_analysis, \
    resonance_margins
from hopperid.model.parameters import get_parameter, parameter_names, set_parameters
from hopperid.model.response import TimeResponse, coordinate_outputs, excitation_vector, frf, \
    harmonic_response, point_outputs, simulate, to_statespace
from hopperid.model.spec import Body, Element, Excitation, Inertia, Model, model_from_dict, \
    model_to_dict, read_model, with_provenance, write_model

__all__ = [
    "Basis", "Body", "Chain", "Element", "Excitation", "Inertia", "LinearModel", "Margin",
    "Model", "Modes", "PAPER_OPERATING_HZ", "TimeResponse", "assemble", "body_transforms",
    "build_basis", "build_chain", "coordinate_outputs", "excitation_vector", "frf",
    "generalized_force", "get_parameter", "harmonic_response", "modal_analysis",
    "model_from_dict", "model_to_dict", "parameter_derivative", "parameter_names",
    "point_jacobian", "point_outputs", "read_model", "resonance_margins", "set_parameters",
    "simulate", "to_statespace", "with_provenance", "write_model",
]
