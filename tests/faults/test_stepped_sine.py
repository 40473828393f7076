"""The stepped-sine path end to end: simulate, identify and update without a traceback.

A stepped sine has a line per step (20 here), far fewer than a spectrum: the modal orders
are capped at what the lines determine, and the gross-error screen meets frequency blocks
without a line.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.experiment.checks import supported_orders
from hopperid.errors import IdentificationError
from hopperid.frf.stepped import estimate_frf_stepped_sine, StepSchedule
from tests.faults.conftest import DATA

MODEL = str(DATA / "models" / "scaled_hopper.toml")
SETUP = str(DATA / "setup.toml")


@pytest.fixture(scope="module")
def stepped_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("stepped") / "s.mcap"
    assert main(["simulate", MODEL, "--setup", SETUP, "--test", "stepped-sine",
                 "--duration-s", "40", "--rate-hz", "200", "--out", str(out)]) == 0
    return out


def test_identify_a_stepped_sine_log(capsys, stepped_log):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main(["identify", str(stepped_log), "--setup", SETUP])
    out = capsys.readouterr().out
    assert code == 0 and "stepped-sine" in out


def test_update_from_a_stepped_sine_log(capsys, stepped_log, tmp_path):
    code = main(["update", str(stepped_log), "--setup", SETUP, "--free", "support.c_z",
                 "--out", str(tmp_path / "u.toml")])
    captured = capsys.readouterr()
    assert code in (0, 1) and (tmp_path / "u.toml").exists()
    assert "warning" not in captured.err                        # no All-NaN slice
    assert "support.c_z" in captured.out


def test_stepped_sine_band_keeps_the_steps_inside_it():
    fs, f_steps = 200.0, np.array([5.0, 10.0, 20.0, 40.0])
    t = np.arange(int(4 * fs)) / fs
    n = t.size // 4
    x = np.concatenate([np.sin(2 * np.pi * f * t[:n]) for f in f_steps])
    y = 0.5 * x[np.newaxis]                                     # H = 0.5 at every step
    schedule = StepSchedule(f_steps, np.arange(4) * n, np.arange(1, 5) * n)
    est = estimate_frf_stepped_sine(x[np.newaxis], y, fs, schedule=schedule,
                                    settle_cycles=1, frequency_range_hz=(8.0, 30.0))
    np.testing.assert_allclose(est.frequency_hz, [10.0, 20.0])
    np.testing.assert_allclose(est.H[0, 0], 0.5, rtol=1e-9)
    assert est.settings["steps_outside_band"] == 2
    with pytest.raises(IdentificationError, match="no step of the stepped sine lies in the band"):
        estimate_frf_stepped_sine(x[np.newaxis], y, fs, schedule=schedule, settle_cycles=1,
                                  frequency_range_hz=(41.0, 45.0))


def test_orders_are_capped_at_the_lines_in_the_band():
    f = np.linspace(2, 45, 20)
    assert supported_orders(f, (2.0, 45.0), range(2, 41)) == list(range(2, 20))
    with pytest.raises(IdentificationError, match="3 lines in the band"):
        supported_orders(f[:3], (2.0, 45.0), range(4, 10))
