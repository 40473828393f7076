"""Where the modal step's time goes on the bundled logs, and the refinement's share of it.

Run from the repository root: ``python benchmarks/bench_refine.py [--repeats 3] [--profile]
[--calls]``.

The FRF estimates are those ``hopperid identify --setup data/setup.toml data/logs/chirp.mcap
data/logs/hammer.mcap`` identifies (:func:`hopperid.experiment.identify.identify_logs`).
On each, the modal step (:func:`hopperid.experiment.identify.identify_frf`, pLSCF diagram,
selection, refinement, augmentation, LSFD) is timed in CPU seconds of this process, median
of ``--repeats``, beside a fixed reference workload (a numpy FFT loop) run in the same
minutes, so that runs of two versions of the code can be compared as ratios to it. It prints
the modes and their stds (those of the refined fit) to every digit, for comparing versions,
with ``--profile`` the cProfile entries of :mod:`hopperid.modal`, and with ``--calls`` each
refinement a test's modal step runs (the selected poles' in ``fit_selected``, each trial
of ``augment``, the re-fit after a rejection): its poles, evaluations and CPU seconds.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI (hopperid/cli.py)

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LOGS = [ROOT / "data" / "logs" / "chirp.mcap", ROOT / "data" / "logs" / "hammer.mcap"]

from hopperid.experiment.identify import identify_frf, identify_logs  # noqa: E402
from hopperid.ingest import load_setup  # noqa: E402
from hopperid.model import read_model  # noqa: E402
import hopperid.modal.augment  # noqa: E402
import hopperid.modal.identify  # noqa: E402
from hopperid.settings import FrfSettings  # noqa: E402

#: The CLI's defaults for test logs (``hopperid identify``'s band; orders sized to each test).
BAND_HZ = FrfSettings.band_hz
ORDERS = None


def reference_workload() -> float:
    """CPU seconds of a fixed numpy FFT loop (8 rfft of 2^20 samples)."""
    x = np.random.default_rng(0).standard_normal(2 ** 20)
    t = time.process_time()
    for _ in range(8):
        np.fft.rfft(x)
    return time.process_time() - t


def modal_step(estimates, orders) -> list:
    """The modal results of every estimate (warnings silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [identify_frf(e, "plscf", BAND_HZ, orders) for e in estimates]


def timed(estimates, orders, repeats: int) -> tuple[list[float], list[float]]:
    """Per-test CPU seconds of the modal step and of the reference, median of ``repeats``."""
    step, ref = [], []
    for e in estimates:
        ts, rs = [], []
        for _ in range(repeats):
            rs.append(reference_workload())
            t = time.process_time()
            modal_step([e], orders)
            ts.append(time.process_time() - t)
        step.append(statistics.median(ts))
        ref.append(statistics.median(rs))
    return step, ref


def refinement_calls(estimates, names) -> None:
    """Each refinement of each test's modal step: poles, evaluations, CPU seconds."""
    calls, refine = [], hopperid.modal.identify.refine_poles

    def counted(*args, **kwargs):
        t = time.process_time()
        out = refine(*args, **kwargs)
        calls.append((len(args[2]), out.n_iterations, time.process_time() - t))
        return out

    for module in (hopperid.modal.identify, hopperid.modal.augment):
        module.refine_poles = counted
    for name, e in zip(names, estimates):
        calls.clear()
        modal_step([e], ORDERS)
        print(f"{name}: refinements (poles, evaluations, CPU s): "
              + ", ".join(f"({n}, {k}, {s:.3f})" for n, k, s in calls))
    for module in (hopperid.modal.identify, hopperid.modal.augment):
        module.refine_poles = refine


def print_modes(results, names) -> None:
    for name, res in zip(names, results):
        print(f"-- {name}: {len(res.modes)} modes, orders {min(res.settings['orders'])}-"
              f"{max(res.settings['orders'])}, refined={res.settings.get('refined')}")
        for m in res.modes:
            print(f"   f {m.frequency_hz!r:>22} +- {m.fit_frequency_std_hz!r:<24} "
                  f"zeta {m.damping_ratio!r:>22} +- {m.fit_damping_ratio_std!r}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--calls", action="store_true")
    args = ap.parse_args()
    setup = load_setup(ROOT / "data" / "setup.toml")
    model = read_model(setup.model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ident = identify_logs([str(p) for p in LOGS], setup, model, band_hz=BAND_HZ,
                              orders=ORDERS)
    estimates = [t.frf for t in ident.tests]
    names = [p.name for p in LOGS]
    orders = ORDERS
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    print_modes(modal_step(estimates, orders), names)
    step, ref = timed(estimates, orders, args.repeats)
    for name, s, r in zip(names, step, ref):
        print(f"{name}: modal step {s:.3f} s CPU, reference {r:.3f} s, ratio {s / r:.2f}")
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    if args.calls:
        refinement_calls(estimates, names)
    if args.profile:
        prof = cProfile.Profile()
        prof.runcall(modal_step, estimates, orders)
        out = io.StringIO()
        pstats.Stats(prof, stream=out).sort_stats("cumulative").print_stats("modal", 25)
        print(out.getvalue())


if __name__ == "__main__":
    sys.exit(main())
