"""``hopperid identify`` on a small universal-file set against sdypy-EMA's LSCF + LSFD.

    python benchmarks/bench_uff_identify.py [--runs 3]

The set: 3 accelerance FRFs x 1001 lines (0-250 Hz at 0.25 Hz) of the known 8-DOF system
of ``tests/exchange/uff_system.py`` (modes 12-180 Hz, damping 0.4-8 %, a close pair at
41.0/41.8 Hz, seeded noise), written by pyuff. Both identify the same FRFs, CPU time of
the process, median of ``--runs``:

- hopperid: the file read (pyuff) and :func:`hopperid.exchange.identify.identify_frf_set`
  (``hopperid identify FILE.uff``: orders sized to the peaks, automatic selection,
  refinement, LSFD);
- sdypy-EMA on the same arrays: ``Model(...).get_poles("lscf")`` with ``pol_order_high``
  the highest order hopperid chose (printed), poles chosen by hand at the true
  frequencies (``select_closest_poles``, which hopperid does not need), ``get_constants``
  (LSFD).

Prints each one's modes against the truth (frequency and damping errors) and the ratio.
Needs ``pip install sdypy-EMA`` (benchmark only, not a project dependency).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI does; before numpy

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.experiment.uff_identify import read_frf_files  # noqa: E402
from hopperid.exchange.identify import identify_frf_set  # noqa: E402
from tests.exchange.uff_system import make_system, true_damping_ratio, true_frequency_hz, write_with_pyuff  # noqa: E402


def cpu(fn):
    t = time.process_time()
    out = fn()
    return time.process_time() - t, out


def hopperid_modes(path: Path) -> tuple[np.ndarray, np.ndarray, int]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = identify_frf_set(read_frf_files([path]))
    modes = found.modal.modes
    return (np.array([m.frequency_hz for m in modes]), np.array([m.damping_ratio for m in modes]),
            max(found.modal.settings["orders"]))


def sdypy_modes(s, f_true: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    import sdypy.EMA as EMA

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = EMA.Model(frf=s.H[:, 0, :], freq=s.frequency_hz, lower=2.0, upper=240.0,
                          pol_order_high=order, frf_type="accelerance")  # noqa: E501
        model.get_poles(method="lscf", show_progress=False)
        model.select_closest_poles(list(f_true), f_window=2.0)
        model.get_constants(whose_poles="own", FRF_ind="all")
    return np.asarray(model.nat_freq), np.asarray(model.nat_xi)


def table(name: str, f: np.ndarray, z: np.ndarray, f0: np.ndarray, z0: np.ndarray) -> str:
    cells = []
    for k in range(f0.size):
        j = int(np.argmin(np.abs(f - f0[k]))) if f.size else -1
        if j < 0 or abs(f[j] / f0[k] - 1) > 0.01:
            cells.append(f"{f0[k]:6.1f} Hz missing")
            continue
        cells.append(f"{f0[k]:6.1f} Hz {100 * (f[j] / f0[k] - 1):+.3f}% {100 * (z[j] / z0[k] - 1):+.1f}%")
    return f"{name}: {len(f)} modes\n  " + "\n  ".join(cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    s = make_system(n_responses=3, df_hz=0.25, f_max_hz=250.0)
    path = write_with_pyuff(Path(tempfile.mkdtemp()) / "three.uff", s, binary=True, unit="(m/s^2)/N")
    f0, z0 = true_frequency_hz(s), true_damping_ratio(s)
    print(f"load average {os.getloadavg()[0]:.2f}; {s.H.shape[0]} FRFs x {s.frequency_hz.size} lines")
    ours, theirs = [], []
    for _ in range(args.runs):
        t, (f, z, order) = cpu(lambda: hopperid_modes(path))
        ours.append(t)
        t, (fs, zs) = cpu(lambda: sdypy_modes(s, f0, order))
        theirs.append(t)
    print(table(f"hopperid (orders 2-{order}, automatic selection)", f, z, f0, z0))
    print(table(f"sdypy-EMA LSCF + LSFD (orders up to {order}, poles picked at the true frequencies)",
                fs, zs, f0, z0))
    a, b = statistics.median(ours), statistics.median(theirs)
    print(f"CPU: hopperid {a:.2f} s, sdypy-EMA {b:.2f} s: hopperid / sdypy = {a / b:.2f} "
          f"(medians of {args.runs}; goal <= 1.5)")


if __name__ == "__main__":
    main()
