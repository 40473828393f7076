"""The layout shows the data flow: no subpackage of hopperid imports one above it.

Every ``import``/``from ... import`` in every module is read with :mod:`ast`, including the
lazy ones inside functions, so an import deferred for start-up time still counts.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import hopperid

#: hopperid's subpackages, lowest first: each may import only those before it (and itself).
LAYERS = ("model", "ingest", "frf", "rig", "measurement", "modal", "updating", "exchange",
          "experiment", "design", "figures", "review", "pipeline")

#: Top-level modules any subpackage may import (the command line's shared helpers, errors,
#: the TOML file reader, the forked jobs).
SHARED = {"errors", "options", "formatting", "cli", "tomlfile", "forked", "settings"}

#: Known upward imports (none: the review reads the results files, not the pipeline's cache).
KNOWN: set[tuple[str, str]] = set()

ROOT = Path(hopperid.__file__).parent


@functools.cache
def _modules() -> tuple[tuple[Path, ast.AST], ...]:
    """Every module of the package and its syntax tree (parsed once for all the tests)."""
    return tuple((path, ast.parse(path.read_text())) for path in sorted(ROOT.rglob("*.py")))


def _imported(tree: ast.AST, package: str) -> set[str]:
    """The hopperid modules a module imports (dotted, without the leading ``hopperid.``)."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's own package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                names.add(".".join(base + ([node.module] if node.module else [])))
            elif node.module:
                names.add(node.module)
    return {n.removeprefix("hopperid.") for n in names if n.startswith("hopperid.")}


def upward_imports() -> list[tuple[str, str, str]]:
    """(module path, its subpackage, the higher subpackage it imports), for every offence."""
    rank = {name: i for i, name in enumerate(LAYERS)}
    found = []
    for path, tree in _modules():
        parts = path.relative_to(ROOT).with_suffix("").parts
        if len(parts) < 2:
            continue  # a top-level module (cli, errors, ...): shared by all
        layer = parts[0]
        package = ".".join(("hopperid",) + parts[:-1])
        for name in _imported(tree, package):
            target = name.split(".")[0]
            if target in SHARED or target == layer or (layer, target) in KNOWN:
                continue
            if target not in rank or rank[target] > rank[layer]:
                found.append((str(path.relative_to(ROOT)), layer, name))
    return found


def test_every_subpackage_has_a_layer():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert packages == set(LAYERS)


def test_no_subpackage_imports_one_above_it():
    assert upward_imports() == []


def test_the_check_sees_a_lazy_upward_import():
    tree = ast.parse("def f():\n    from hopperid.pipeline.run import run\n")
    assert _imported(tree, "hopperid.model") == {"pipeline.run"}


#: Third-party libraries confined to one subpackage (the house style).
CONFINED = {"mcap": "ingest", "mcap_ros2": "ingest", "rerun": "review"}


def test_mcap_only_in_ingest_and_rerun_only_in_review():
    found = []
    for path, tree in _modules():
        layer = path.relative_to(ROOT).parts[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            else:
                continue
            found += [(str(path.relative_to(ROOT)), n) for n in names
                      if CONFINED.get(n.split(".")[0], layer) != layer]
    assert found == []
