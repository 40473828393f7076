"""The layout shows the data flow: no module of hopperid imports one above it, none in a cycle.

Every import in every module is read with :mod:`ast`, in every form: ``import hopperid.x``,
``from hopperid.x import y``, ``from hopperid import x``, relative ones (``from .. import
pipeline``), ``importlib.import_module("hopperid.x")`` / ``__import__`` with a literal name,
and the lazy ones inside functions, so an import deferred for start-up time still counts.
Top-level modules count too: the shared ones may import only each other, and only the
command line's dispatcher (``cli``, ``__main__``) and the package's ``__init__`` sit above
every stage.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

import hopperid

#: hopperid's subpackages, lowest first: each may import only those before it (and itself).
LAYERS = ("model", "ingest", "frf", "rig", "measurement", "modal", "updating", "exchange",
          "experiment", "design", "figures", "review", "pipeline")

#: Top-level modules any subpackage may import (the command line's shared helpers, errors,
#: the TOML file reader, the forked jobs, the stages' defaults, diagnostics as data). They
#: import no subpackage.
SHARED = {"errors", "options", "formatting", "tomlfile", "forked", "settings", "findings", "memory"}

#: Top-level modules above every stage: the dispatcher of the sub-commands (it imports the
#: one being run by name, from ``cli.COMMANDS``) and the package itself.
TOP = {"cli", "__main__", "__init__"}

#: Known upward imports (none: the review reads the results files, not the pipeline's cache).
KNOWN: set[tuple[str, str]] = set()

ROOT = Path(hopperid.__file__).parent


def _name(path: Path) -> str:
    """The dotted module name of a file of the package (``hopperid.modal.ssi``)."""
    parts = ("hopperid",) + path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: Modules by dotted name: (whether it is a package's ``__init__``, its syntax tree).
Modules = dict[str, tuple[bool, ast.AST]]


@functools.cache
def _modules() -> Modules:
    """Every module of the package (parsed once for all the tests)."""
    return {_name(path): (path.name == "__init__.py", ast.parse(path.read_text()))
            for path in sorted(ROOT.rglob("*.py"))}


@pytest.fixture(scope="module", autouse=True)
def _parsed_for_this_module_only():
    """Drop the parsed modules after this module's tests: their syntax trees (about 300 000
    objects) would otherwise stay in the worker to the end, scanned by every later full
    garbage collection (a worker ended with 622 000 objects with them, 252 000-365 000
    without)."""
    yield
    _modules.cache_clear()


def _literal_import(node: ast.Call) -> str | None:
    """The module a call ``importlib.import_module("...")`` / ``__import__("...")`` names."""
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if name in ("import_module", "__import__") and node.args and \
            isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
        return node.args[0].value
    return None


def _imported(tree: ast.AST, package: str, known: set[str] | None = None) -> set[str]:
    """The hopperid modules a module imports (dotted, without the leading ``hopperid.``).

    ``package`` is the module's own package (for relative imports); ``from X import y``
    counts ``X.y`` when that is a module of ``known`` (the names of every module)."""
    known = known or set()
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's own package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            subs = {f"{module}.{a.name}" for a in node.names} & known
            names.update(subs)
            if len(subs) < len(node.names):      # also names from the module itself
                names.add(module)
        elif isinstance(node, ast.Call) and (literal := _literal_import(node)):
            names.add(literal)
    return {n.removeprefix("hopperid.") for n in names if n.startswith("hopperid.") or n == "hopperid"}


def _graph(modules: Modules) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (each resolved to the nearest module)."""
    graph = {}
    for name, (is_package, tree) in modules.items():
        deps = set()
        package = name if is_package else name.rsplit(".", 1)[0]
        for target in _imported(tree, package, set(modules)):
            full = f"hopperid.{target}" if target != "hopperid" else target
            while full not in modules and "." in full:
                full = full.rsplit(".", 1)[0]
            if full != name:
                deps.add(full)
        graph[name] = deps
    return graph


def _layer(name: str) -> str:
    """A module's layer: its subpackage, or its own name for a top-level module."""
    parts = name.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def _allowed(layer: str, target: str) -> bool:
    rank = {name: i for i, name in enumerate(LAYERS)}
    if layer in TOP or target == layer or (layer, target) in KNOWN:
        return True
    if layer in SHARED:
        return target in SHARED
    return target in SHARED or (target in rank and rank[target] <= rank[layer])


def upward_imports(modules: Modules | None = None) -> list[tuple[str, str, str]]:
    """(module, its layer, the module above it that it imports), for every offence."""
    return sorted((name, _layer(name), target) for name, deps in _graph(modules or _modules()).items()
                  for target in deps if not _allowed(_layer(name), _layer(target)))


def import_cycles(modules: Modules | None = None) -> list[list[str]]:
    """Every set of modules that import each other round (Tarjan's strongly connected
    components of more than one module), lazy imports included. An ``__init__`` importing
    its submodules is not a cycle: a submodule's import of ``from pkg import sub`` counts
    as importing ``pkg.sub``."""
    graph = _graph(modules or _modules())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_every_subpackage_and_top_level_module_has_a_layer():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert packages == set(LAYERS)
    top = {p.stem for p in ROOT.glob("*.py")}
    assert top == SHARED | TOP


def test_no_module_imports_one_above_it():
    assert upward_imports() == []


def test_no_import_cycle():
    assert import_cycles() == []


@pytest.mark.parametrize("source, package, expected", [
    ("def f():\n    from hopperid.pipeline.run import run\n", "hopperid.model", {"pipeline.run"}),
    ("import hopperid.pipeline.run\n", "hopperid.model", {"pipeline.run"}),
    ("from hopperid import pipeline\n", "hopperid.model", {"pipeline"}),
    ("from .. import pipeline\n", "hopperid.model", {"pipeline"}),
    ("from ..pipeline.run import run\n", "hopperid.model", {"pipeline.run"}),
    ("import importlib\nimportlib.import_module('hopperid.pipeline.run')\n", "hopperid.model",
     {"pipeline.run"}),
    ("__import__('hopperid.review')\n", "hopperid.model", {"review"}),
])
def test_the_check_sees_every_import_form(source, package, expected):
    known = {"hopperid.pipeline", "hopperid.pipeline.run", "hopperid.review"}
    assert _imported(ast.parse(source), package, known) == expected


def test_the_check_fails_on_an_upward_import_and_a_cycle():
    """The checks themselves can fail: a shared module importing a stage, a stage importing
    one above it, and two modules importing each other (one of them lazily)."""
    fake = {"hopperid.errors": (False, "import hopperid.model\n"),
            "hopperid.model": (True, ""),
            "hopperid.model.a": (False, "def f():\n    from hopperid.model import b\n"),
            "hopperid.model.b": (False, "from hopperid.model.a import f\nfrom .. import review\n"),
            "hopperid.review": (True, "")}
    modules = {name: (is_package, ast.parse(text)) for name, (is_package, text) in fake.items()}
    assert upward_imports(modules) == [("hopperid.errors", "errors", "hopperid.model"),
                                       ("hopperid.model.b", "model", "hopperid.review")]
    assert import_cycles(modules) == [["hopperid.model.a", "hopperid.model.b"]]


#: Third-party libraries confined to one subpackage (the house style).
CONFINED = {"mcap": "ingest", "mcap_ros2": "ingest", "rerun": "review"}


def test_mcap_only_in_ingest_and_rerun_only_in_review():
    found = []
    for name, (_, tree) in _modules().items():
        layer = _layer(name)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            else:
                continue
            found += [(name, n) for n in names
                      if CONFINED.get(n.split(".")[0], layer) != layer]
    assert found == []
