"""Drop patterns of the virtual rig and what the measurement makes of them.

Oracle: the rig's truth (which indices it dropped) against the stamps of the written
streams, and the known clock offsets against the measurement's map of recorded samples.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from hopperid.model import build_chain
from hopperid.measurement.measurement import known_on_grid, measurement_from_recording
from hopperid.rig import DropPattern, simulate_test
from hopperid.rig.drops import pattern_indices
from tests.rig.conftest import TRUE

RATE_HZ = 200.0


def test_pattern_draws_random_drops_and_bursts_where_asked():
    rng = np.random.default_rng(0)
    pattern = DropPattern(fraction=0.01, burst_samples=40, burst_starts_s=(2.0, 5.0),
                          topics=("/a",))
    drops = pattern_indices(pattern, "/a", 2000, RATE_HZ, rng)
    assert set(range(400, 440)) | set(range(1000, 1040)) <= set(drops)
    assert 80 < len(drops) <= 100
    assert pattern_indices(pattern, "/b", 2000, RATE_HZ, rng).size == 0
    with pytest.raises(ValueError, match="burst"):
        pattern_indices(DropPattern(burst_samples=40, burst_starts_s=(9.9,)), "/a", 2000,
                        RATE_HZ, rng)


@pytest.fixture(scope="module")
def offset_burst(model, setup):
    """20 s chirp; sensor s2 on a clock 1.3 ms late, with a 40-sample burst at 4 s."""
    drops = DropPattern(burst_samples=40, burst_starts_s=(4.0,), topics=("/rig/imu/s2",))
    recording, truth = simulate_test(model, setup, "chirp", duration_s=20.0, rate_hz=RATE_HZ,
                                     seed=3, true_parameters=TRUE, drops=drops,
                                     clock_offsets_s={"/rig/imu/s2": 0.0013})
    return recording, truth


def test_truth_records_the_pattern_and_every_dropped_index(offset_burst):
    recording, truth = offset_burst
    assert truth.settings["drops"]["burst_samples"] == 40
    by_topic = {s.topic: s for s in truth.streams}
    assert by_topic["/rig/imu/s2"].dropped_indices == tuple(range(800, 840))
    assert all(s.dropped == 0 for t, s in by_topic.items() if t != "/rig/imu/s2")
    s2 = next(s for s in recording.streams if s.topic == "/rig/imu/s2")
    assert s2.samples == 4000 - 40 and s2.checks.gaps == 40


def test_measurement_marks_the_gap_on_the_shifted_grid(offset_burst, model, setup):
    recording, _ = offset_burst
    m = measurement_from_recording(recording, setup, model, build_chain(model))
    assert m.inputs_known.all()
    rows = [k for k, name in enumerate(m.channel_names) if name.startswith("s2.")]
    others = [k for k in range(len(m.channel_names)) if k not in rows]
    assert m.outputs_known[others].all()
    missing = np.flatnonzero(~m.outputs_known[rows[0]])
    # the common span starts at s2's first stamp (the latest): s2 is on the grid, and its
    # slots 800-839 are grid samples 800-839; the other streams are shifted onto it
    assert missing.tolist() == list(range(800, 840))
    assert (~m.outputs_known[rows]).sum(axis=1).tolist() == [40] * len(rows)
    assert dict(m.missing_samples) == {"/rig/imu/s2": 40}


def test_a_gap_in_a_shifted_stream_widens_by_the_shift_spread(offset_burst, model, setup):
    """Move the burst to s1, which the grid (s2's clock) sees 0.26 samples early."""
    recording, _ = offset_burst
    s1 = next(s for s in recording.streams if s.topic == "/rig/imu/s1")
    s2 = next(s for s in recording.streams if s.topic == "/rig/imu/s2")
    grid = s2.stamp_ns[0] + np.arange(3000) * 5_000_000                 # s2's clock, 200 Hz
    keep = np.ones(s1.samples, bool)
    keep[1000:1010] = False
    holed = SimpleNamespace(stamp_ns=s1.stamp_ns[keep], checks=s1.checks)
    known = known_on_grid(holed, grid)
    # grid k lies 0.26 samples after s1's slot k: grid 999 (between slots 999 and 1000)
    # to 1009 rest on missing slots, widened by 2 on either side
    assert np.flatnonzero(~known).tolist() == list(range(997, 1012))
