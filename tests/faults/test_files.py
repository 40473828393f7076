"""Malformed setup, model and pipeline files: a one-line error naming file and key, or a
valid file; never a traceback. Cut or flipped at any byte, or a value replaced by a bad one.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.errors import HopperidError
from hopperid.ingest import load_setup
from hopperid.model import read_model
from hopperid.pipeline.settings import load_pipeline
from tests.faults.conftest import DATA, FAST, REPO, THOROUGH

SETUP = (DATA / "setup.toml").read_bytes()
MODEL = (DATA / "models" / "scaled_hopper.toml").read_bytes()
PIPELINE = (REPO / "pipelines" / "scaled_hopper.toml").read_bytes()
LOADERS = {"setup": (SETUP, load_setup), "model": (MODEL, read_model),
           "pipeline": (PIPELINE, load_pipeline)}
BAD_VALUES = ["nan", "inf", "-inf", "-1.0", "0.0", "1e30", "1e-30", '"text"', "[]", "true"]


def _load(tmp_path, kind: str, data: bytes):
    """Load the damaged file; return None or the error (which must name the file)."""
    path = tmp_path / f"damaged_{kind}.toml"
    path.write_bytes(data)
    if kind == "setup":      # its rig.model is relative to the bundled folder
        data = data.replace(b'"models/', f'"{DATA}/models/'.encode())
        path.write_bytes(data)
    if kind == "pipeline":
        data = data.replace(b'"../', f'"{REPO}/'.encode())
        path.write_bytes(data)
    try:
        LOADERS[kind][1](path)
    except HopperidError as exc:
        text = str(exc)
        assert "\n" not in text.strip() and str(path) in text, text
        return exc
    except FileNotFoundError as exc:   # a damaged path value: names the missing file
        assert exc.filename or str(exc)
        return exc
    return None


def _cut_or_flip(kind: str, position: float, value: int, cut: bool) -> bytes:
    data = LOADERS[kind][0]
    pos = int(position * (len(data) - 1))
    if cut:
        return data[:pos]
    damaged = bytearray(data)
    damaged[pos] = value
    return bytes(damaged)


@pytest.mark.parametrize("kind", sorted(LOADERS))
@FAST
@given(position=st.floats(0.0, 1.0), value=st.integers(0, 255), cut=st.booleans())
def test_cut_or_flipped_text_file(tmp_path, kind, position, value, cut):
    _load(tmp_path, kind, _cut_or_flip(kind, position, value, cut))


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(LOADERS))
@THOROUGH
@given(position=st.floats(0.0, 1.0), value=st.integers(0, 255), cut=st.booleans())
def test_cut_or_flipped_text_file_thorough(tmp_path, kind, position, value, cut):
    _load(tmp_path, kind, _cut_or_flip(kind, position, value, cut))


def _numeric_sites(data: bytes) -> list[tuple[int, int, str]]:
    """(start, end, key path hint) of every number in the file's key = value lines."""
    text = data.decode()
    sites = []
    for m in re.finditer(r"(?m)^(\w+)\s*=\s*([-+0-9.eE]+)\s*(#.*)?$", text):
        sites.append((m.start(2), m.end(2), m.group(1)))
    for m in re.finditer(r"(\w+) = ([-+0-9.eE]+)(?=[ ,}])", text):   # inline tables
        line = text[text.rfind("\n", 0, m.start()) + 1:]
        table = re.match(r"(\w+)\s*=", line)
        sites.append((m.start(2), m.end(2), m.group(1) if table is None else
                      f"{table.group(1)}|{m.group(1)}"))
    for m in re.finditer(r"(\w+) = \[([^\]]*)\]", text):           # lists of numbers
        for n in re.finditer(r"[-+]?[0-9][0-9.eE+-]*", m.group(2)):
            sites.append((m.start(2) + n.start(), m.start(2) + n.end(), m.group(1)))
    return sites


@pytest.mark.parametrize("kind", sorted(LOADERS))
@FAST
@given(which=st.integers(0, 10**6), bad=st.sampled_from(BAD_VALUES))
def test_a_bad_value_is_refused_naming_its_key(tmp_path, kind, which, bad):
    data = LOADERS[kind][0]
    sites = _numeric_sites(data)
    start, end, key = sites[which % len(sites)]
    damaged = data[:start] + bad.encode() + data[end:]
    error = _load(tmp_path, kind, damaged)
    if error is not None and isinstance(error, HopperidError) and "TOML" not in str(error):
        assert any(k in str(error) for k in key.split("|")), (key, str(error))


def test_known_bad_values_are_refused(tmp_path):
    """The cases of issue 12, each by name."""
    cases = {
        "setup": [(b"position_m = [0.110, 0.260, 0.300]", b"position_m = [nan, 0.260, 0.300]",
                   "sensor[0].position_m")],
        "model": [(b"stiffness_n_m = { x = 35e3, y = 35e3, z = 80e3 }",
                   b"stiffness_n_m = { x = 1e30, y = 35e3, z = 80e3 }",
                   "element[0].stiffness_n_m.x"),
                  (b"mass_kg = 0.1068", b"mass_kg = 1e-12", "body[1].mass_kg")],
    }
    for kind, items in cases.items():
        for old, new, key in items:
            error = _load(tmp_path, kind, LOADERS[kind][0].replace(old, new, 1))
            assert error is not None and key in str(error), (kind, key, error)
    error = _load(tmp_path, "setup", "# é\n".encode("latin-1") + SETUP)
    assert error is not None and "not UTF-8" in str(error)
