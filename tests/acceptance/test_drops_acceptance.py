"""Issue 10 acceptance: logs that dropped messages identify as the same test without drops.

Oracle: the same virtual-rig test (same seed, hence the same noise) logged whole, and
the rig's truth of which messages were dropped. Logs: :mod:`tests.acceptance.rig_logs`
(``sweep_drops``, ``hammer_drops``: 0.2 % random drops per stream; :func:`burst_log`:
bursts of 5, 40 and 200 samples in one sensor or in the force stream).
"""

from __future__ import annotations

import warnings

import pytest

from hopperid.experiment.update import update_from_identification
from tests.acceptance.rig_logs import SHARED, burst_log, identify

#: Relative tolerances against the same test without drops: frequency, damping ratio.
FREQUENCY_TOL, DAMPING_TOL = 0.0005, 0.02
#: A sensor stream and the force stream of each test kind.
FORCE_TOPIC = {"sweep": "/rig/force", "hammer": "/rig/hammer"}
SENSOR_TOPIC = "/rig/imu/s2"


@pytest.fixture(scope="session")
def drops_identification(campaign):
    return identify(campaign, ["sweep_drops", "hammer_drops"])


def paired(identification) -> dict:
    """``{model mode: identified mode}``; unpaired modes under negative keys."""
    out = {}
    for k, mode in enumerate(identification.modes):
        out[mode.model_mode if mode.model_mode is not None else -1 - k] = mode
    return out


def compare(whole, dropped) -> list[str]:
    """What differs: modes lost or made up, frequencies and damping out of tolerance."""
    a, b = paired(whole), paired(dropped)
    problems = [f"lost model mode {k + 1}" for k in a if k >= 0 and k not in b]
    problems += [f"made-up mode at {m.frequency_hz:.2f} Hz" for k, m in b.items() if k < 0 or k not in a]
    for k in sorted(set(a) & set(b)):
        df = b[k].frequency_hz / a[k].frequency_hz - 1
        dz = b[k].damping_ratio / a[k].damping_ratio - 1
        if abs(df) > FREQUENCY_TOL or abs(dz) > DAMPING_TOL:
            problems.append(f"mode {k + 1}: frequency {100 * df:+.3f} %, damping {100 * dz:+.2f} %")
    return problems


@pytest.mark.slow
def test_random_drops_keep_every_mode_and_value(both_identification, drops_identification):
    assert len(both_identification.modes) == 7
    assert compare(both_identification, drops_identification) == []


@pytest.mark.slow
def test_random_drops_are_counted_and_costed(drops_identification):
    """Every test says how many samples it lost and what that did to the FRF variance."""
    for test in drops_identification.tests:
        settings = test.frf.settings
        assert set(settings["missing_samples"].values()) == {int(round(0.002 * 12000 if
                   "sweep" in test.measurement.sources[0] else 0.002 * 24000))}
        assert 0 < settings["gap_variance_rise_mean"] < 0.05
        assert settings["gap_lines_lost_fraction"] == 0
        assert any("samples missing across 7 streams" in w and "variance rose" in w
                   for w in drops_identification.warnings)


@pytest.mark.slow
def test_random_drops_move_the_update_by_less_than_its_std(campaign, both_update,
                                                         drops_identification):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dropped = update_from_identification(drops_identification, campaign.model, list(SHARED))
    for name in SHARED:
        whole, moved = both_update.parameters[name], dropped.parameters[name]
        assert abs(moved.value - whole.value) < whole.std, (
            f"{name}: {whole.value:.6g} -> {moved.value:.6g}, std {whole.std:.3g}")


@pytest.fixture(scope="session")
def single_identification(campaign):
    """Identification of one log alone, cached per name."""
    cache: dict = {}

    def get(name: str):
        if name not in cache:
            cache[name] = identify(campaign, [name])
        return cache[name]
    return get


@pytest.mark.slow
@pytest.mark.parametrize("samples", [5, 40, 200])
@pytest.mark.parametrize("where", ["sensor", "force"])
@pytest.mark.parametrize("base", ["sweep", "hammer"])
def test_bursts_make_up_no_mode_and_lose_none(single_identification, base, where, samples):
    topic = SENSOR_TOPIC if where == "sensor" else FORCE_TOPIC[base]
    for placement in (0, 1):
        problems = compare(single_identification(base),
                           single_identification(burst_log(base, samples, topic, placement)))
        assert [p for p in problems if "mode at" in p or "lost" in p] == [], (placement, problems)
