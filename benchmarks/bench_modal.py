"""hopperid pLSCF vs sdypy-EMA LSCF vs python-control ERA on the same synthetic FRFs.

Run: ``python benchmarks/bench_modal.py``. Needs ``pip install sdypy-EMA`` (benchmark only).
Prints per-mode relative errors of natural frequency and damping ratio against the truth
of the seeded 7-DOF system of ``tests/modal/modal_synthetic.py``, and wall times.
"""

from __future__ import annotations

import importlib.util
import pathlib
import time
import warnings

import numpy as np

from hopperid.modal import identify_era, identify_plscf, plscf_diagram

ROOT = pathlib.Path(__file__).resolve().parents[1]
BAND = (3.0, 42.0)
ORDERS = range(2, 41)


def _synthetic():
    spec = importlib.util.spec_from_file_location(
        "modal_synthetic", ROOT / "tests" / "modal" / "modal_synthetic.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _sdypy(d, approx_hz):
    import sdypy.EMA as EMA

    rows = d.H.reshape(-1, d.H.shape[2])
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = EMA.Model(frf=rows, freq=d.frequency_hz, lower=BAND[0], upper=BAND[1],
                          pol_order_high=max(ORDERS), frf_type="accelerance")
        model.get_poles(method="lscf", show_progress=False)
        t_poles = time.perf_counter() - t0
        model.select_closest_poles(list(approx_hz), f_window=1.0)
    return np.asarray(model.nat_freq), np.asarray(model.nat_xi), t_poles


def _row(name, f, z, f0, z0, modes):
    cells = []
    for k in modes:
        j = int(np.argmin(np.abs(f - f0[k]))) if len(f) else -1
        if j < 0 or abs(f[j] / f0[k] - 1) > 0.02:
            cells.append("     missing      ")
            continue
        cells.append(f"{100 * (f[j] / f0[k] - 1):+7.3f}% {100 * (z[j] / z0[k] - 1):+7.2f}%")
    print(f"{name:<22}" + " ".join(cells))


def run(label, d, modes, syn):
    f0, z0 = syn.true_frequency_hz(d), syn.true_damping_ratio(d)
    print(f"\n== {label}: {d.H.shape[0]} outputs x {d.H.shape[1]} inputs, "
          f"{d.frequency_hz.size} lines; cells: freq error, damping error (relative)")
    print(" " * 22 + " ".join(f"{f0[k]:>8.3f} Hz z={z0[k]:.3f}" for k in modes))
    plscf_diagram(d.frequency_hz, d.H, band_hz=BAND, orders=ORDERS)  # warm-up (BLAS)
    t = time.perf_counter()
    plscf_diagram(d.frequency_hz, d.H, band_hz=BAND, orders=ORDERS, variance=d.variance)
    t_diag = time.perf_counter() - t
    t = time.perf_counter()
    plain = identify_plscf(d.frequency_hz, d.H, band_hz=BAND, orders=ORDERS,
                           variance=d.variance, refine=False)
    t_plain = time.perf_counter() - t
    t = time.perf_counter()
    full = identify_plscf(d.frequency_hz, d.H, band_hz=BAND, orders=ORDERS,
                          variance=d.variance)
    t_full = time.perf_counter() - t
    t = time.perf_counter()
    era = identify_era(d.frequency_hz, d.H, band_hz=BAND, orders=range(4, 2 * max(ORDERS) + 1, 2))
    t_era = time.perf_counter() - t
    _row("hopperid pLSCF", plain.frequency_hz, plain.damping_ratio, f0, z0, modes)
    _row("hopperid pLSCF+ML", full.frequency_hz, full.damping_ratio, f0, z0, modes)
    _row("python-control ERA", era.frequency_hz, era.damping_ratio, f0, z0, modes)
    try:
        fs, zs, t_sd = _sdypy(d, f0[list(modes)])
        _row("sdypy-EMA LSCF", fs, zs, f0, z0, modes)
    except ImportError:
        t_sd = float("nan")
        print("sdypy-EMA not installed: pip install sdypy-EMA")
    print(f"times [s]: hopperid diagram {t_diag:.3f} | pLSCF auto {t_plain:.2f} | "
          f"pLSCF+ML auto {t_full:.2f} | ERA auto {t_era:.2f} | sdypy LSCF poles {t_sd:.2f}"
          f"  -> sdypy / hopperid diagram = {t_sd / t_diag:.1f}x")
    print(f"hopperid reported {len(full.modes)} modes (pLSCF+ML), {len(era.modes)} (ERA); "
          f"sdypy selection is manual (given the true frequencies)")


def main() -> None:
    syn = _synthetic()
    run("two references (hammer + electromagnet)", syn.make_frf(inputs=(0, 1)), range(7), syn)
    run("electromagnet only (modes 3, 4 weak)", syn.make_frf(inputs=(0,)), syn.XZ_MODES, syn)


if __name__ == "__main__":
    main()
