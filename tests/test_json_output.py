"""Every command's ``--json`` prints strict JSON (``json.loads`` reads it): numpy bools,
integers and floats, arrays and NaN all pass through the one encoder
(:func:`hopperid.formatting.json_text`)."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from hopperid.cli import COMMANDS, build_parser, main
from hopperid.formatting import json_text, jsonable
from tests.exchange.uff_system import make_system, write_with_pyuff
from tests.pipeline.conftest import fixed_project

DATA = "data"
MODEL, SETUP = f"{DATA}/models/scaled_hopper.toml", f"{DATA}/setup.toml"
HAMMER = f"{DATA}/logs/hammer.mcap"


def _commands(tmp_path, tmp_path_factory) -> dict[str, list[list[str]]]:
    return {
        "modes": [["modes", MODEL, "--band", "7,9"], ["modes", MODEL, "--undamped"]],
        "ingest": [["ingest", HAMMER, "--setup", SETUP]],
        # the universal file's band 5-60 Hz (4 modes, 0.1 s): its JSON has every kind of
        # value the whole band's 8 modes (2 s) have
        "identify": [["identify", HAMMER, "--setup", SETUP],
                     ["identify", str(write_with_pyuff(tmp_path / "lab.uff", make_system(), binary=False)),
                      "--band", "5,60"]],
        "update": [["update", HAMMER, "--setup", SETUP, "--free", "support.c_z",
                    "--out", str(tmp_path / "u.toml")]],
        "design": [["design", MODEL, "--operating-hz", "7,10"]],
        "run": [["run", str(fixed_project(tmp_path_factory)), "--out", str(tmp_path / "r"),
                 "--no-plots"]],
    }


#: The commands run here: all with ``--json`` but a Dask campaign (not quick). ``run``, the
#: longest, is under ``-m slow``; tests/pipeline/test_run.py reads its ``--json`` in the
#: default suite too.
RUN = ["modes", "ingest", "identify", "update", "design",
       pytest.param("run", marks=pytest.mark.slow)]


def _with_json() -> set[str]:
    """The commands whose parser has a ``--json`` option."""
    found = set()
    for name in COMMANDS:
        sub = next(a for a in build_parser(name)._actions
                   if isinstance(a, argparse._SubParsersAction)).choices[name]
        if any("--json" in a.option_strings for a in sub._actions):
            found.add(name)
    return found


def test_every_command_with_json_is_run_here():
    missing = _with_json() - {"modes", "ingest", "identify", "update", "design", "run", "campaign"}
    assert not missing, f"--json of {missing} not run here"


@pytest.mark.parametrize("name", RUN)
def test_every_commands_json_is_read_by_json_loads(name, tmp_path, tmp_path_factory, capsys,
                                                   monkeypatch):
    monkeypatch.chdir(__file__.rsplit("/tests/", 1)[0])
    for argv in _commands(tmp_path, tmp_path_factory)[name]:
        code = main([*argv, "--json"])
        out = capsys.readouterr().out
        assert code in (0, 1), argv
        assert isinstance(json.loads(out), dict), argv


def test_the_encoder_takes_numpy_and_non_finite_values():
    doc = {"clear": np.bool_(True), "n": np.int64(3), "f": np.float32(0.5),
           "a": np.array([1.0, np.nan, np.inf]), "z": np.complex128(1 + 2j), 4: (np.nan,),
           "p": __import__("pathlib").Path("/x")}
    back = json.loads(json_text(doc))
    assert back == {"clear": True, "n": 3, "f": 0.5, "a": [1.0, None, None],
                    "z": {"real": 1.0, "imag": 2.0}, "4": [None], "p": "/x"}
    assert jsonable(math.inf) is None and type(jsonable(np.bool_(False))) is bool
