"""Meta-test: every function a hopperid subpackage exports (its ``__all__``, and the
top-level ``hopperid`` names) documents each of its arguments in a numpydoc Parameters
section."""

import importlib
import inspect
import pkgutil

import pytest

import hopperid


#: Modules whose functions are exported one module at a time.
FIGURE_MODULES = ("hopperid.figures.plots", "hopperid.figures.shapes")


def _exported():
    out = [(f"hopperid.{name}", getattr(hopperid, name)) for name in hopperid.__all__]
    for info in pkgutil.iter_modules(hopperid.__path__):
        if not info.ispkg:
            continue
        module = importlib.import_module(f"hopperid.{info.name}")
        for name in getattr(module, "__all__", ()):
            out.append((f"hopperid.{info.name}.{name}", getattr(module, name)))
    for name in FIGURE_MODULES:  # the figures package exports nothing (matplotlib stays lazy)
        module = importlib.import_module(name)
        out += [(f"{name}.{n}", getattr(module, n)) for n in module.__all__]
    return [(name, f) for name, f in out if inspect.isfunction(f)]


EXPORTED = _exported()


@pytest.mark.parametrize("name, function", EXPORTED, ids=[n for n, _ in EXPORTED])
def test_exported_function_documents_its_arguments(name, function):
    doc = inspect.getdoc(function) or ""
    assert "Parameters\n----------" in doc, f"{name} has no numpydoc Parameters section"
    section = doc.split("Parameters\n----------", 1)[1]
    for parameter in inspect.signature(function).parameters:
        assert parameter in section, f"{name} does not document {parameter!r}"
