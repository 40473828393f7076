"""Bad numeric option values: ``argument --NAME: ...`` and exit 2, before any work."""

from __future__ import annotations

import re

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


def test_an_exclusion_of_a_channel_no_test_has_is_refused(capsys, tmp_path):
    """``--exclude S3.Z`` was reported as applied while nothing was left out."""
    code, err = _exit_code(capsys, ["update", str(DATA / "logs" / "hammer.mcap"), "--setup",
                                    SETUP, "--free", "support.c_z", "--exclude", "S3.Z",
                                    "--out", str(tmp_path / "u.toml")])
    assert code == 2 and "exclude 'S3.Z': no test has that channel (did you mean s3.z?)" in err
    assert not (tmp_path / "u.toml").exists()


@pytest.mark.parametrize("entry, message", [("s3.z:44-38", "LO <= HI"),
                                            ("s3.z:a-b", "expected CHANNEL[:LO-HI]")])
def test_a_bad_exclusion_in_a_pipeline_file_is_refused_on_loading(tmp_path, entry, message):
    from hopperid.errors import PipelineFileError
    from hopperid.pipeline.settings import load_pipeline
    from tests.faults.conftest import REPO

    text = (REPO / "pipelines" / "scaled_hopper.toml").read_text().replace('"../', f'"{REPO}/')
    path = tmp_path / "p.toml"
    path.write_text(text.replace("regularization = 0.0", f'regularization = 0.0\nexclude = ["{entry}"]'))
    with pytest.raises(PipelineFileError, match=rf"p\.toml: update\.exclude\[0\]: .*{re.escape(message)}"):
        load_pipeline(path)


@pytest.mark.parametrize("text, single, expected", [
    ("2,45", False, (2.0, 45.0)), ("7.96", True, (7.96, 7.96)), ("7,10", True, (7.0, 10.0)),
    ("10,7", True, (10.0, 7.0)),          # the range is the caller's to check
    ("7.96", False, None), ("1,2,3", True, None), ("2-45", True, None), ("", True, None),
])
def test_one_band_parser_for_every_band_option(text, single, expected):
    """``options.band_values``: the syntax of ``--band`` (identify, modes) and of the
    design's ``--operating-hz``, which also takes one frequency."""
    from hopperid.options import band_values

    if expected is None:
        with pytest.raises(ValueError, match="expected LO,HI in Hz"):
            band_values(text, single=single)
    else:
        assert band_values(text, single=single) == expected
