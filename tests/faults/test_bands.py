"""Bands beyond what a record holds: above its Nyquist frequency there are only aliases
(a 200 Hz log with ``--band 2,500`` gave modes at 92 and 99 Hz with MPC > 0.98)."""

from __future__ import annotations

import contextlib
import io
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopperid.cli import main
from tests.faults.conftest import DATA, FAST

SETUP = str(DATA / "setup.toml")
HAMMER = str(DATA / "logs" / "hammer.mcap")          # sampled at 200 Hz: Nyquist 100 Hz


@FAST
@given(high=st.floats(100.01, 5000.0), command=st.sampled_from(["identify", "update", "output-only"]))
def test_a_band_above_nyquist_is_refused(capsys, tmp_path_factory, high, command):
    extra = (["--free", "support.c_z", "--out", str(tmp_path_factory.mktemp("u") / "u.toml")]
             if command == "update" else ["--output-only"] if command == "output-only" else [])
    command = "identify" if command == "output-only" else command
    code = main([command, HAMMER, "--setup", SETUP, "--band", f"2,{high!r}", *extra])
    err = capsys.readouterr().err
    assert code == 2 and "above the Nyquist frequency 100 Hz" in err and err.count("\n") == 1


def test_a_pipeline_band_above_nyquist_is_refused(capsys, tmp_path):
    pipeline = tmp_path / "p.toml"
    pipeline.write_text(f"""[pipeline]
name = "band"
setup = "{SETUP}"
logs = ["{HAMMER}"]
out = "{tmp_path / 'out'}"

[frf]
band_hz = [2.0, 500.0]
""")
    assert main(["run", str(pipeline), "--no-cache", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "the band 2-500 Hz reaches above the Nyquist frequency 100 Hz" in err and "Traceback" not in err


@pytest.fixture(scope="module")
def identified_to_100_hz():
    """``(code, stdout, stderr)`` of ``hopperid identify HAMMER --band 2,100``: the band cut
    to the anti-alias filter's passband, 2-80 Hz (one identification for the tests below)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["identify", HAMMER, "--setup", SETUP, "--band", "2,100"])
    return code, out.getvalue(), err.getvalue()


def test_a_band_into_the_anti_alias_filter_is_cut_to_its_passband(identified_to_100_hz):
    """2-100 Hz at 200 Hz gave 9 modes, two of them (92, 99 Hz) the filter's; cut to 80 Hz
    the model's 7 are found, and the cut is said."""
    code, out, err = identified_to_100_hz
    assert code == 0
    rows = [line.split() for line in out.splitlines() if re.match(r"\s+\d+\s", line)]
    assert len(rows) == 7 and max(float(r[1]) for r in rows) < 40.0     # the model's 7
    assert "the band 2-100 Hz is cut to 2-80 Hz" in err


def test_the_test_line_counts_what_the_table_lists(identified_to_100_hz):
    """``identify`` said "10 modes" under a table of 7: one count, the rest named (on the
    2-80 Hz band the cut above leaves)."""
    code, out, _ = identified_to_100_hz
    assert code == 0
    rows = [line for line in out.splitlines() if re.match(r"\s+\d+\s", line)]
    found = re.search(r"references hammer, (\d+) modes(?:, (\d+) in the table \((\d+) not "
                      r"resolved\))?", out)
    listed = int(found.group(2) or found.group(1))
    assert listed == len(rows)
    assert out.count("\nnot resolved: ") == int(found.group(3) or 0)


def test_a_band_of_too_few_lines_is_said_in_the_users_terms(capsys):
    """Was ``plscf_poles: band_hz=(10.0, 10.05) holds 1 lines, need >= 8``."""
    assert main(["identify", HAMMER, "--setup", SETUP, "--band", "10,10.05"]) == 2
    err = capsys.readouterr().err
    assert "lines in the band 10-10.05 Hz: too few" in err and "plscf_poles" not in err


def test_a_time_column_in_ms_is_suspected(tmp_path, capsys):
    """Was ``pre_trigger_s=0.01 must be >= 0``: a table whose time_s column holds ms (the
    log's first 10 s, 2000 samples: as a 2000 s record at 1 Hz it is as long and as slow)."""
    import dataclasses

    import pandas as pd

    from hopperid.ingest import read_log
    from hopperid.ingest.writers import write_log

    log = read_log(HAMMER)
    first = tuple(dataclasses.replace(s, values=s.values[:, :2000], stamp_ns=s.stamp_ns[:2000],
                                      time_s=s.time_s[:2000]) for s in log.streams)
    write_log(dataclasses.replace(log, streams=first), tmp_path / "h.csv")
    frame = pd.read_csv(tmp_path / "h.csv")
    stamps = frame.pop("stamp_ns")
    frame.insert(0, "time_s", (stamps - stamps.iloc[0]) / 1e6)         # ms, named time_s
    frame.to_csv(tmp_path / "ms.csv", index=False)
    assert main(["identify", str(tmp_path / "ms.csv"), "--setup", SETUP]) == 2
    assert "what a time column in ms read as s gives" in capsys.readouterr().err
