"""hopperid's output-only identification (SSI-cov, lines apart) vs pyOMA2's SSI-cov.

Run from the repository root: ``python benchmarks/bench_operational.py [--seeds 21,22,23]``.
Needs ``pip install pyOMA-2`` (benchmark only, not a project dependency).

Data: the virtual rig's operating test (issue 25 acceptance: 300 s at 200 Hz, the worn rig
``TRUE`` of ``tests/acceptance/rig_logs.py``, the magnet's lines at 7.96, 15.92 and 23.88 Hz,
random flow forces at the outlet, the 18 accelerometer channels, no force), one log per
seed; and the universal file of the four upper-corner accelerometers at 2 kHz (120 s,
58b), as ``hopperid identify FILE.uff --output-only --band 2,45`` reads it.

- hopperid: :func:`hopperid.modal.ssi.identify_ssi_cov` on the measurement's channels
  (automatic selection, lines found and removed, jackknife std), band 2-45 Hz.
- pyOMA2: ``SingleSetup(data, fs)``, ``SSI(name="SSIcov", method="cov", br=..., ordmax=100)``
  (br: hopperid's block rows, and pyOMA2's default 20), ``run_by_name``, then
  ``mpe(sel_freq=<the TRUE frequencies>, order_in="find_min")`` (order 80 when no order is
  stable for every frequency): an analyst who already knows
  where the modes are (pyOMA2 has no automatic harmonic detection; its clustering needs
  tuning per record). The UFF record is decimated to 250 Hz first (as hopperid does).

``--uff-only``: that record written as a 58b file (pyuff) and identified by the command
``hopperid identify FILE.uff --output-only --band 2,45 --json`` (its wall time), then the
CPU time of reading the file and identifying, hopperid against pyOMA2 (pyuff's reader,
decimated to 250 Hz) in this process.

Cells: frequency error %, damping-ratio error % per true mode (``-`` when missing);
hopperid's count of modes within 0.5 % / 20 %, lines reported as modes and spurious modes.
Last, the coverage of hopperid's jackknife std over every matched mode of every record.
Times: CPU time of this process (one BLAS thread), the identification step alone.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("TQDM_DISABLE", "1")        # pyOMA2's progress bars

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.ingest.logcache import read_log_cached  # noqa: E402
from hopperid.measurement.measurement import measurement_from_recording  # noqa: E402
from hopperid.model import build_basis  # noqa: E402
from hopperid.modal.ssi import SsiSettings, _block_rows, identify_ssi_cov  # noqa: E402
from tests.acceptance.rig_logs import (LOGS, Campaign, LogSpec, TRUE,  # noqa: E402
                                       operational_channels, true_modes)

BAND = (2.0, 45.0)
LINES_HZ = np.array([1, 2, 3]) * 50 / (2 * np.pi)
clock = time.process_time


def pyoma2_ssicov(y: np.ndarray, rate_hz: float, sel_hz: np.ndarray, br: int
                  ) -> tuple[np.ndarray, np.ndarray, float]:
    """pyOMA2 SSI-cov with the modes picked at ``sel_hz`` [Hz]: (f, zeta, CPU seconds)."""
    from pyoma2.algorithms import SSI
    from pyoma2.setup import SingleSetup

    logging.getLogger("pyoma2").setLevel(logging.ERROR)
    t0 = clock()
    setup = SingleSetup(y.T.copy(), fs=rate_hz)
    algo = SSI(name="SSIcov", method="cov", br=br, ordmax=100)
    setup.add_algorithms(algo)
    setup.run_by_name("SSIcov")
    setup.mpe("SSIcov", sel_freq=list(sel_hz), order_in="find_min")
    result = setup["SSIcov"].result
    found = np.asarray(result.Fn, float)
    if found.size < len(sel_hz) or not np.all(np.isfinite(found)):   # none stable: order 80
        setup.mpe("SSIcov", sel_freq=list(sel_hz), order_in=80)
        result = setup["SSIcov"].result
    seconds = clock() - t0
    f, z = np.asarray(result.Fn, float), np.asarray(result.Xi, float)
    keep = np.isfinite(f) & np.isfinite(z)
    return f[keep], z[keep], seconds


#: hopperid's (error / std) of frequency and damping over every matched mode of every record.
Z_SCORES: list[tuple[float, float]] = []


def hopperid_ssicov(y: np.ndarray, rate_hz: float, f_true, z_true
                    ) -> tuple[np.ndarray, np.ndarray, list, float]:
    t0 = clock()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = identify_ssi_cov(y, rate_hz, band_hz=BAND)
    seconds = clock() - t0
    modes = result.modal.modes
    for m in modes:                 # the jackknife std against the truth
        k = int(np.argmin(np.abs(np.asarray(f_true) / m.frequency_hz - 1)))
        if abs(f_true[k] / m.frequency_hz - 1) < 0.03:
            Z_SCORES.append(((m.frequency_hz - f_true[k]) / m.fit_frequency_std_hz,
                             (m.damping_ratio - z_true[k]) / m.fit_damping_ratio_std))
    return (np.array([m.frequency_hz for m in modes]), np.array([m.damping_ratio for m in modes]),
            [h.frequency_hz for h in result.harmonics], seconds)


def cells(f: np.ndarray, z: np.ndarray, f_true: np.ndarray, z_true: np.ndarray
          ) -> tuple[list[str], int, int, int]:
    """Per true mode 'df% dz%' of the nearest estimate within 3 %; (cells, good, lines,
    spurious)."""
    out, good, used = [], 0, set()
    for ft, zt in zip(f_true, z_true):
        j = int(np.argmin(np.abs(f / ft - 1))) if f.size else -1
        if j < 0 or abs(f[j] / ft - 1) > 0.03:
            out.append(f"{'-':>15}")
            continue
        used.add(j)
        df, dz = 100 * (f[j] / ft - 1), 100 * (z[j] / zt - 1)
        good += abs(df) < 0.5 and abs(dz) < 20
        out.append(f"{df:+7.2f} {dz:+6.1f}")
    lines = int(sum(np.any(np.abs(f / h - 1) < 0.003) for h in LINES_HZ)) if f.size else 0
    return out, good, lines, f.size - len(used)


def report(label: str, y: np.ndarray, rate_hz: float, f_true, z_true, decimate: int = 1) -> None:
    print(f"\n== {label}: {y.shape[0]} channels, {y.shape[1]} samples at {rate_hz:g} Hz")
    print("   cells: frequency error %, damping error % per true mode")
    print(f"{'method':<30}" + "".join(f"{f:>13.3f} Hz" for f in f_true)
          + "   ok  lines  spur   CPU [s]")
    f, z, lines_found, t_hop = hopperid_ssicov(y, rate_hz, f_true, z_true)
    row, good, lines, spur = cells(f, z, f_true, z_true)
    print(f"{'hopperid SSI-cov (auto)':<30}" + " ".join(row)
          + f" {good:>4} {lines:>5} {spur:>5} {t_hop:9.2f}")
    print(f"{'':<30}harmonics listed: {', '.join(f'{h:.4f}' for h in lines_found)} Hz")
    yd, rate = y, rate_hz
    if decimate > 1:
        from scipy.signal import decimate as scipy_decimate

        yd, rate = scipy_decimate(y, decimate, ftype="fir", axis=1, zero_phase=True), rate_hz / decimate
    for br in sorted({_block_rows(SsiSettings(), rate, BAND, y.shape[0]), 20}):
        try:
            f, z, t_py = pyoma2_ssicov(yd, rate, np.asarray(f_true), br)
        except Exception as exc:  # noqa: BLE001 - report the peer's failure, go on
            print(f"{f'pyOMA2 SSI-cov br={br} (picked)':<30}failed: {type(exc).__name__}: {exc}")
            continue
        row, good, lines, spur = cells(f, z, f_true, z_true)
        print(f"{f'pyOMA2 SSI-cov br={br} (picked)':<30}" + " ".join(row)
              + f" {good:>4} {lines:>5} {spur:>5} {t_py:9.2f}")


def pyoma2_from_uff(path: Path, sel_hz: np.ndarray, decimate: int, br: int
                    ) -> tuple[np.ndarray, np.ndarray, float]:
    """pyOMA2 on a universal file: read with pyuff (pyOMA2 reads no UFF), decimated, SSI-cov
    picked at ``sel_hz``: (f, zeta, CPU seconds of it all)."""
    import pyuff
    from scipy.signal import decimate as scipy_decimate

    t0 = clock()
    sets = [d for d in pyuff.UFF(str(path)).read_sets() if d.get("type") == 58]
    y = np.array([d["data"] for d in sets], float)
    rate = 1.0 / sets[0]["abscissa_inc"]
    y = scipy_decimate(y - y.mean(axis=1, keepdims=True), decimate, ftype="fir", axis=1,
                       zero_phase=True)
    f, z, seconds = pyoma2_ssicov(y, rate / decimate, sel_hz, br)
    return f, z, clock() - t0


def uff_file_report(folder: Path) -> None:
    """The 58b file of the four upper-corner accelerometers (2 kHz, 120 s) through
    ``hopperid identify FILE.uff --output-only --band 2,45 --json`` (its wall time, and the
    library call's CPU time in this process) against pyOMA2 on the same file."""
    import json
    import subprocess

    from hopperid.experiment.uff_operational import identify_uff_operational
    from tests.acceptance.rig_logs import write_operational_uff

    channels = operational_channels(seed=31, duration_s=120.0, rate_hz=2000.0)
    path = write_operational_uff(folder / "running_58b.uff", channels, binary=True)
    truth = channels[3]
    f_true, z_true = np.array(truth.frequency_hz[:6]), np.array(truth.damping_ratio[:6])
    print(f"\n== UFF 58b file {path.name} ({path.stat().st_size / 1e6:.1f} MB): 4 accelerometers, "
          "2 kHz, 120 s; the rod mode unobserved")
    wall = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "hopperid", "identify", str(path), "--output-only",
                          "--band", f"{BAND[0]:g},{BAND[1]:g}", "--json"], capture_output=True,
                         text=True, check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall = time.perf_counter() - wall
    doc = json.loads(out.stdout)
    f = np.array([m["frequency_hz"] for m in doc["modes"]])
    z = np.array([m["damping_ratio"] for m in doc["modes"]])
    row, good, lines, spur = cells(f, z, f_true, z_true)
    print(f"{'method':<30}" + "".join(f"{x:>13.3f} Hz" for x in f_true) + "   ok  lines  spur")
    print(f"{'hopperid identify (command)':<30}" + " ".join(row) + f" {good:>4} {lines:>5} {spur:>5}")
    heard = ", ".join(f"{h['frequency_hz']:.4f}" for h in doc["harmonics"])
    print(f"{'':<30}harmonics listed: {heard} Hz; the command's wall time {wall:.2f} s "
          "(start-up and imports included)")
    t0 = clock()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        identify_uff_operational([path], band_hz=BAND)
    t_hop = clock() - t0
    rows = [_block_rows(SsiSettings(), 2000.0 / 8, BAND, 4), 20]
    for br in sorted(set(rows)):
        f, z, t_py = pyoma2_from_uff(path, f_true, 8, br)
        row, good, lines, spur = cells(f, z, f_true, z_true)
        print(f"{f'pyOMA2 SSI-cov br={br} (picked)':<30}" + " ".join(row)
              + f" {good:>4} {lines:>5} {spur:>5}")
        print(f"{'':<30}CPU time, file read + identification: hopperid {t_hop:.2f} s, pyOMA2 "
              f"{t_py:.2f} s (hopperid / pyOMA2 = {t_hop / t_py:.2f})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="21,22,23,24,25,26",
                        help="seeds of the 300 s operating logs (21: the acceptance test's)")
    parser.add_argument("--no-uff", action="store_true", help="skip the 2 kHz UFF record")
    parser.add_argument("--uff-only", action="store_true",
                        help="only the UFF 58b file (hopperid identify FILE.uff vs pyOMA2)")
    args = parser.parse_args()
    if args.uff_only:
        with tempfile.TemporaryDirectory() as tmp:
            uff_file_report(Path(tmp))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Campaign(Path(tmp))
        basis = build_basis(campaign.model)
        for seed in (int(s) for s in args.seeds.split(",")):
            name = "operating" if seed == LOGS["operating"].seed else f"operating_{seed}"
            LOGS.setdefault(name, LogSpec("operating", seed, TRUE, duration_s=300.0))
            truth = true_modes(campaign.model, campaign.truth(name))
            m = measurement_from_recording(read_log_cached(campaign.log(name)),
                                           campaign.setups["bundled"], campaign.model,
                                           basis.chain, output_only=True)
            report(f"operating log, seed {seed}", m.outputs, m.sample_rate_hz,
                   truth.frequency_hz, truth.damping_ratio)
    if not args.no_uff:
        t, values, _, truth = operational_channels(seed=31, duration_s=120.0, rate_hz=2000.0)
        hopper = np.array(truth.frequency_hz[:6]), np.array(truth.damping_ratio[:6])
        report("UFF record (4 hopper accelerometers, 2 kHz, 120 s; the rod mode unobserved)",
               values - values.mean(axis=1, keepdims=True), 2000.0, *hopper, decimate=8)
        with tempfile.TemporaryDirectory() as tmp:
            uff_file_report(Path(tmp))
    z = np.array(Z_SCORES)
    print(f"\n== hopperid's jackknife std against the truth, {len(z)} modes of every record: "
          f"within 2 std: frequency {np.mean(np.abs(z[:, 0]) < 2):.0%}, damping "
          f"{np.mean(np.abs(z[:, 1]) < 2):.0%}; RMS of error/std: frequency "
          f"{np.sqrt(np.mean(z[:, 0] ** 2)):.2f}, damping {np.sqrt(np.mean(z[:, 1] ** 2)):.2f} "
          "(1 when honest, < 1 conservative)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
