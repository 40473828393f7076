"""The virtual test rig: simulate lab tests of the hopper on its model and log them.

:func:`simulate_test` (chirp, stepped sine, random, hammer) returns the
:class:`~hopperid.ingest.Recording` a lab logger would have written and the
:class:`Truth` behind it; ``hopperid simulate`` writes both (log + ``.truth.json``).
"""

from hopperid.rig.sensors import ACCELEROMETER, FORCE, GYRO, NOISELESS, AntiAlias, ChannelSpec, \
    anti_alias_filter
from hopperid.rig.drops import DropPattern
from hopperid.rig.simulate import TESTS, RigOptions, decay_time_s, simulate_test, with_ideal
from hopperid.rig.truth import StreamTruth, Truth, read_truth, truth_path, write_truth

__all__ = [
    "ACCELEROMETER", "AntiAlias", "ChannelSpec", "DropPattern", "FORCE", "GYRO", "NOISELESS", "RigOptions",
    "StreamTruth", "TESTS", "Truth", "anti_alias_filter", "decay_time_s", "read_truth",
    "simulate_test", "truth_path", "with_ideal", "write_truth",
]
