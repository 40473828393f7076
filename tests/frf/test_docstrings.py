"""Meta-test: every public function of hopperid.frf documents each of its arguments."""

import inspect

import pytest

import hopperid.frf as frf

PUBLIC_FUNCTIONS = [name for name in frf.__all__ if inspect.isfunction(getattr(frf, name))]


@pytest.mark.parametrize("name", PUBLIC_FUNCTIONS)
def test_public_function_documents_its_arguments(name):
    function = getattr(frf, name)
    doc = inspect.getdoc(function) or ""
    assert "Parameters\n----------" in doc, f"{name} has no numpydoc Parameters section"
    section = doc.split("Parameters\n----------", 1)[1]
    for parameter in inspect.signature(function).parameters:
        assert parameter in section, f"{name} does not document {parameter!r}"
