"""Benchmark: the drop-aware FRF of a sweep against the whole-record one (issue 10).

The same virtual-rig sweep (60 s at 1 kHz, the bundled setup's 6 sensors = 18 channels)
logged whole and with 0.2 % of each stream's messages dropped at random: the pipeline's
FRF step (:func:`hopperid.measurement.frfs.estimate_test_frf`) on each. The dropped log's
includes re-estimating the missing samples (:func:`hopperid.frf.gaps.refill_gaps`) and
the variance cost (:func:`hopperid.frf.gaps.gap_variance_ratio`). Prints both times
(best of 5), their ratio (goal <= 1.5) and the largest FRF difference over its std.

Run: python benchmarks/bench_frf_gaps.py
"""

from __future__ import annotations

import tempfile
import timeit
import warnings
from pathlib import Path

import numpy as np

from hopperid.model import build_chain, read_model
from hopperid.measurement.frfs import estimate_test_frf
from hopperid.measurement.measurement import measurement_from_recording
from hopperid.rig.drops import DropPattern
from hopperid.rig.simulate import simulate_test
from tests.acceptance.rig_logs import MODEL_FILE, TRUE, setup_text, write_setup

RATE_HZ, SECONDS, BAND_HZ = 1000.0, 60.0, (2.0, 45.0)


def measurements():
    model = read_model(MODEL_FILE)
    with tempfile.TemporaryDirectory() as folder:
        setup = write_setup(Path(folder) / "setup.toml", setup_text())
    chain = build_chain(model)
    out = []
    for drops in (DropPattern(), DropPattern(fraction=0.002)):
        recording, _ = simulate_test(model, setup, "chirp", duration_s=SECONDS, rate_hz=RATE_HZ,
                                     band_hz=BAND_HZ, seed=1, true_parameters=TRUE, drops=drops)
        out.append(measurement_from_recording(recording, setup, model, chain))
    return out


def main() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        whole, dropped = measurements()

        def run(m):
            return estimate_test_frf(m, "chirp", BAND_HZ)
        t_whole = min(timeit.repeat(lambda: run(whole), number=1, repeat=5))
        t_drop = min(timeit.repeat(lambda: run(dropped), number=1, repeat=5))
        a, b = run(whole), run(dropped)
    z = np.abs(b.H - a.H) / np.sqrt(2 * b.H_variance)
    print(f"whole-record FRF, 60 s at 1 kHz, 18 channels: {t_whole * 1e3:8.1f} ms")
    print(f"drop-aware FRF, 0.2 % dropped per stream:    {t_drop * 1e3:8.1f} ms")
    print(f"ratio drop-aware / whole-record: {t_drop / t_whole:.2f} (goal <= 1.5)")
    print(f"largest |H_dropped - H_whole| / std: {np.max(z):.2f}; "
          f"variance rise {100 * b.settings['gap_variance_rise_mean']:.2g} % on average")


if __name__ == "__main__":
    main()
