"""Bad numeric option values: ``argument --NAME: ...`` and exit 2, before any work."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.cli import main
from tests.faults.conftest import DATA, FAST

MODEL = str(DATA / "models" / "scaled_hopper.toml")
SETUP = str(DATA / "setup.toml")
LOG = str(DATA / "logs" / "chirp.mcap")
#: (command line without the option, option, a bad value condition) per numeric option.
OPTIONS = {
    "--operating-hz": (["modes", MODEL], lambda v: not v > 0),
    "--required-margin": (["modes", MODEL], lambda v: not v >= 0),
    "--max-order": (["identify", LOG, "--setup", SETUP], None),
    "--regularization": (["update", LOG, "--setup", SETUP, "--free", "rod.b", "--out",
                          "/nonexistent/x.toml"], lambda v: not v >= 0),
    "--duration-s": (["simulate", MODEL, "--setup", SETUP, "--out", "/nonexistent/x.mcap"],
                     lambda v: not v > 0),
    "--rate-hz": (["simulate", MODEL, "--setup", SETUP, "--out", "/nonexistent/x.mcap"],
                  lambda v: not v > 0),
    "--drop-fraction": (["simulate", MODEL, "--setup", SETUP, "--out", "/nonexistent/x.mcap"],
                        lambda v: not 0 <= v <= 1),
    "--amplitude-n": (["simulate", MODEL, "--setup", SETUP, "--out", "/nonexistent/x.mcap"],
                      lambda v: not v > 0),
}
NON_FINITE = ["nan", "inf", "-inf", "1e400", "abc"]


def _exit_code(capsys, argv) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:       # argparse refuses the value
        code = exc.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize("option", sorted(OPTIONS))
@pytest.mark.parametrize("text", NON_FINITE)
def test_non_finite_or_garbage_value_is_refused(capsys, option, text):
    argv, _ = OPTIONS[option]
    code, err = _exit_code(capsys, [*argv, option, text])
    assert code == 2 and f"argument {option}:" in err and "Traceback" not in err


@pytest.mark.parametrize("option", sorted(o for o, (_, bad) in OPTIONS.items() if bad))
@FAST
@given(value=st.floats(-1e6, 1e6))
def test_out_of_range_value_is_refused(capsys, option, value):
    argv, bad = OPTIONS[option]
    if not bad(value):
        return                 # a valid value: the command would run (not tested here)
    code, err = _exit_code(capsys, [*argv, option, repr(value)])
    assert code == 2 and f"argument {option}:" in err


@pytest.mark.parametrize("option, text", [("--band", "1,nan"), ("--band", "5,1"),
                                          ("--band", "0,inf"), ("--max-order", "1")])
def test_bands_and_orders(capsys, option, text):
    code, err = _exit_code(capsys, ["identify", LOG, "--setup", SETUP, option, text])
    assert code == 2 and f"argument {option}:" in err
