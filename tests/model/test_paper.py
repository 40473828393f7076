"""The model reproduces the paper's published results.

Reference: S. Nukeshev, V. Slavov, D. Karaivanov, A. Balabekova, Z. Zhaksylykova,
"Forced vibrations of the hopper of fertilizer applying machine", section 4 (natural
frequencies in Hz and natural forms in relative units), with Table 1 as read in
shared/reference/TABLE1.md.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from hopperid.cli import main
from hopperid.modal import mac
from hopperid.model import assemble, modal_analysis, read_model

MODEL = Path(__file__).parents[2] / "data" / "models" / "scaled_hopper.toml"

# Section 4, "Natural frequencies, Hz" (listed from high to low).
PAPER_FREQUENCIES_HZ = np.array([34.59, 20.26, 17.92, 14.96, 12.58, 10.40, 5.95])
# Section 4, "Natural forms (relative units)"; columns x1, y1, z1, thx1, thy1, thz1, x2.
PAPER_FORMS = np.array([
    [0.00, 0.00, 0.00, 0.00, 0.02, 0.00, -0.99],
    [0.00, -0.09, 0.00, -0.99, 0.00, -0.01, 0.00],
    [0.01, 0.00, -0.99, 0.00, -0.08, 0.00, 0.01],
    [0.28, 0.00, 0.01, 0.00, -0.96, 0.00, 0.01],
    [0.00, 0.01, 0.00, -0.01, 0.00, -0.99, 0.00],
    [0.00, 0.60, 0.00, -0.80, 0.00, 0.07, 0.00],
    [0.23, 0.00, 0.00, 0.00, 0.97, 0.00, 0.01],
])


@pytest.fixture(scope="module")
def modes():
    return modal_analysis(assemble(read_model(MODEL)))


def test_natural_frequencies_match_paper_within_0p1_percent(modes):
    # The paper lists the undamped natural frequencies of C phi = omega^2 M phi.
    computed = np.sort(modes.undamped_frequency_hz)[::-1]
    np.testing.assert_allclose(computed, PAPER_FREQUENCIES_HZ, rtol=1e-3)


def test_natural_forms_match_paper_with_mac_0p99(modes):
    order = np.argsort(modes.frequency_hz)[::-1]
    values = np.diag(mac(PAPER_FORMS.T, modes.shapes[:, order]))
    assert np.all(values >= 0.99), values


def test_shapes_are_unit_normalised_like_the_paper(modes):
    np.testing.assert_allclose(np.linalg.norm(modes.shapes, axis=0), 1.0)
    np.testing.assert_allclose(np.linalg.norm(PAPER_FORMS, axis=1), 1.0, atol=0.02)


def test_free_vibrations_die_out_within_about_one_second(modes):
    # Section 4: "free oscillations decrease over a limited period of time, about 1 s".
    # The slowest hopper mode decays to 1/e in 1/(zeta omega); ~3-12 % damping on the
    # hopper modes (TABLE1.md) puts that well under a second.
    hopper = [k for k in range(7) if abs(modes.shapes[6, k]) < 0.5]
    decay_s = 1.0 / (modes.damping_ratio[hopper] * 2 * np.pi * modes.frequency_hz[hopper])
    assert decay_s.max() < 2.0


def test_modes_cli_json_reproduces_paper(capsys):
    assert main(["modes", str(MODEL), "--json", "--undamped"]) == 0
    doc = json.loads(capsys.readouterr().out)
    freqs = np.array([m["undamped_frequency_hz"] for m in doc["modes"]])
    np.testing.assert_allclose(np.sort(freqs)[::-1], PAPER_FREQUENCIES_HZ, rtol=1e-3)
    keys = ["x1", "y1", "z1", "theta_x1", "theta_y1", "theta_z1", "x2"]
    shapes = np.array([[m["shape"][k] for k in keys] for m in doc["modes"]]).T
    order = np.argsort(freqs)[::-1]
    assert np.all(np.diag(mac(PAPER_FORMS.T, shapes[:, order])) >= 0.99)
    for m in doc["modes"]:
        assert set(m) >= {"mode", "frequency_hz", "undamped_frequency_hz", "damping_ratio",
                          "shape"}
        # |lambda| / 2 pi of a damped mode lies close to, and is reported apart from, the
        # undamped frequency
        assert m["frequency_hz"] == pytest.approx(m["undamped_frequency_hz"], rel=2e-3)


def test_modes_cli_shows_one_frequency_unless_asked(capsys):
    assert main(["modes", str(MODEL), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert all("undamped_frequency_hz" not in m and "damped_frequency_hz" not in m
               for m in doc["modes"])
    assert [m["mode"] for m in doc["modes"]] == list(range(1, 8))
    assert main(["modes", str(MODEL)]) == 0
    header = capsys.readouterr().out.splitlines()[1]
    assert "f [Hz]" in header and "fd" not in header and "undamped" not in header


def test_operating_point_is_clear_of_resonance_as_the_paper_concludes(capsys):
    # Section 4: the scaled model "will work outside the resonance frequencies (7.96 Hz)".
    assert main(["modes", str(MODEL)]) == 0
    out = capsys.readouterr().out
    assert "7.96 Hz" in out and "RESONANCE" not in out and "too close" not in out
