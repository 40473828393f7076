"""Universal files cut or with values that no FRF holds: an error naming the file (and
dataset), never a dataset dropped unsaid, nor LAPACK's complaints on stdout."""

from __future__ import annotations

import dataclasses
import functools
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.errors import LogFormatError
from hopperid.exchange.read import read_uff
from tests.exchange.uff_system import make_system, write_with_pyuff
from tests.faults.conftest import FAST, THOROUGH


@functools.cache
def _file(binary: bool) -> bytes:
    path = Path(tempfile.mkdtemp()) / "lab.uff"
    write_with_pyuff(path, make_system(n_responses=4), binary=binary)
    return path.read_bytes()


def _cut_anywhere(tmp_path, binary, position):
    data = _file(binary)
    cut = int(position * (len(data) - 1)) + 1
    path = tmp_path / "cut.uff"
    path.write_bytes(data[:cut])
    whole = read_uff(_whole(tmp_path, binary))
    try:
        got = read_uff(path)
    except LogFormatError as exc:
        assert "cut.uff" in str(exc)
        return
    # read: only where the cut falls after a dataset's closing line (nothing of the
    # next one begun), and then the datasets before it, whole
    assert data[:cut].rstrip().endswith(b"-1") and data[cut:].lstrip()[:2] == b"-1"
    assert len(got.functions) <= len(whole.functions)
    for f, g in zip(got.functions, whole.functions):
        np.testing.assert_array_equal(f.values, g.values)


def _whole(tmp_path, binary) -> Path:
    path = tmp_path / "whole.uff"
    path.write_bytes(_file(binary))
    return path


CUT = given(binary=st.booleans(), position=st.floats(0.0, 0.999))
test_a_cut_universal_file_is_refused = FAST(CUT(_cut_anywhere))
test_a_cut_universal_file_thorough = pytest.mark.slow(THOROUGH(CUT(_cut_anywhere)))


@pytest.mark.parametrize("binary", [False, True])
def test_a_file_cut_inside_its_last_dataset_is_refused(tmp_path, binary):
    data = _file(binary)
    path = tmp_path / "cut.uff"
    path.write_bytes(data[: len(data) - 300])
    with pytest.raises(LogFormatError, match=r"cut\.uff: the file ends inside a dataset"):
        read_uff(path)


def test_a_text_file_cut_after_the_minus_one_of_a_value_is_refused(tmp_path):
    """A cut inside a value line right after the ``-1`` of ``  -1.83e-02`` left a last
    line ``  -1`` that passed for a closing one, and pyuff dropped the cut dataset unsaid
    (found by hypothesis in the thorough variant above)."""
    data = _file(False)
    later = data.index(b"\n    58", data.index(b"\n    58") + 1)     # the second dataset
    value = re.compile(rb"\n  -1\.\d").search(data, later)           # its first "-1." value
    assert value is not None
    path = tmp_path / "cut.uff"
    path.write_bytes(data[: value.start() + len(b"\n  -1")])
    with pytest.raises(LogFormatError, match=r"cut\.uff: the file ends inside a dataset"):
        read_uff(path)


def _with_value(tmp_path, binary: bool, channel: int, point: int, value) -> Path:
    s = make_system(n_responses=3)
    H = s.H.copy()
    if value == "zeros":
        H[channel] = 0.0
    else:
        H[channel, 0, point] = value
    with np.errstate(invalid="ignore", over="ignore"):    # the writer scales nan and inf
        return write_with_pyuff(tmp_path / "odd.uff", dataclasses.replace(s, H=H),
                                binary=binary)


@FAST
@given(binary=st.booleans(), channel=st.integers(0, 2), point=st.integers(1, 1999),
       value=st.sampled_from([np.inf, -np.inf, 1e200, 1e305, "zeros"]))
def test_a_value_no_frf_holds_is_refused_naming_dataset_and_point(tmp_path, capfd, binary,
                                                                   channel, point, value):
    """One huge value gave 0 modes and 177 LAPACK lines on stdout; all zeros 0 modes
    unsaid. (pyuff writes inf as 1.8e308 and nan as 0: the text test below has them.)"""
    from hopperid.cli import main

    path = _with_value(tmp_path, binary, channel, point, value)
    code = main(["identify", str(path), "--json"])
    out, err = capfd.readouterr()
    assert code == 2 and out == "" and f"odd.uff: dataset {channel}" in err
    assert ("every value is zero" if value == "zeros" else f"at point {point}") in err


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "9.99999999999e+999"])
def test_a_non_finite_number_in_the_text_is_refused(tmp_path, text):
    data = _file(False).decode()
    first = re.search(r"\n( *-?\d\.\d{11}e[+-]\d\d)", data)    # dataset 0's first value
    start, end = first.span(1)
    path = tmp_path / "odd.uff"
    path.write_text(data[:start] + text.rjust(end - start) + data[end:])
    with pytest.raises(LogFormatError, match=r"odd\.uff: dataset 0 \(58\): non-finite value"):
        read_uff(path)
