"""Meta-test: every function a hopperid subpackage exports (its ``__all__``, and the
top-level ``hopperid`` names) documents each of its arguments in a numpydoc Parameters
section."""

import importlib
import inspect
import pkgutil

import pytest

import hopperid

#: Exported functions whose Parameters section is still to be written (issue 15 left them;
#: shrink this list, never grow it).
NOT_YET = {
    "design": {"check", "meets", "modes_at", "read_catalogue", "read_uncertainty",
               "uncertainty_from_results"},
    "model": {"body_transforms", "build_basis", "build_chain", "coordinate_outputs",
              "excitation_vector", "generalized_force", "get_parameter", "harmonic_response",
              "model_from_dict", "model_to_dict", "parameter_derivative",
              "parameter_names", "point_outputs", "set_parameters", "with_provenance",
              "write_model"},
    "rig": {"decay_time_s", "read_truth", "truth_path", "with_ideal", "write_truth"},
    "updating": {"frf_error_db", "frf_residuals", "frf_test_from_estimate", "residuals",
                 "result_json", "write_updated_model"},
}


def _exported():
    out = [(f"hopperid.{name}", getattr(hopperid, name)) for name in hopperid.__all__]
    for info in pkgutil.iter_modules(hopperid.__path__):
        if not info.ispkg:
            continue
        module = importlib.import_module(f"hopperid.{info.name}")
        for name in getattr(module, "__all__", ()):
            if name not in NOT_YET.get(info.name, ()):
                out.append((f"hopperid.{info.name}.{name}", getattr(module, name)))
    return [(name, f) for name, f in out if inspect.isfunction(f)]


EXPORTED = _exported()


@pytest.mark.parametrize("name, function", EXPORTED, ids=[n for n, _ in EXPORTED])
def test_exported_function_documents_its_arguments(name, function):
    doc = inspect.getdoc(function) or ""
    assert "Parameters\n----------" in doc, f"{name} has no numpydoc Parameters section"
    section = doc.split("Parameters\n----------", 1)[1]
    for parameter in inspect.signature(function).parameters:
        assert parameter in section, f"{name} does not document {parameter!r}"


def test_the_allowlist_names_only_exported_functions_without_parameters():
    for package, names in NOT_YET.items():
        module = importlib.import_module(f"hopperid.{package}")
        for name in names:
            doc = inspect.getdoc(getattr(module, name)) or ""
            assert "Parameters\n----------" not in doc, f"{package}.{name} is done: unlist it"
