"""hopperid identify vs sdypy-EMA LSCF + LSFD vs python-control ERA on virtual-rig logs.

Run from the repository root: ``python benchmarks/bench_identify.py [--cli-runs 3]``.
Needs ``pip install sdypy-EMA`` (benchmark only, not a project dependency).

The logs are those of the acceptance tests (``tests/acceptance/rig_logs.py``: a 60 s
chirp of the magnet and a 120 s hammer test on the worn rig, fixed seeds), simulated into
a temporary folder. Every method gets the same FRFs: those of the Identification's tests
(``Identification.tests[i].frf``), band 2-45 Hz.

- hopperid: :func:`hopperid.experiment.identify.identify_logs` (logs -> FRFs -> pLSCF,
  automatic selection, merging of the tests); also its modal step alone on the FRFs.
- sdypy-EMA: ``Model(frf, freq, lower=2, upper=45, pol_order_high=20)`` (polynomial orders
  2..40, the range hopperid uses), ``get_poles("lscf")``, ``select_closest_poles`` given the
  *model file's* natural frequencies of the modes the test's reference excites (what a
  user with a model would give it; ``f_window=1`` Hz, under the 2 Hz mode spacing), then
  ``get_constants()`` (LSFD).
- python-control ERA: impulse responses from the FRFs
  (:func:`hopperid.modal.era.frf_to_irf`, lines outside the band zeroed), then
  ``control.eigensys_realization(YY, r, dt=dt)`` at r = 40 and at r = 2 x the number of
  model modes the reference excites; the poles in band with damping ratio < 30 % are kept.

With two tests, the peers take each mode from the sweep if the model says the magnet
excites it, else from the hammer. Cells: frequency error %, damping-ratio error % of the
estimate nearest the true mode (within 2 %); "spurious" counts the estimates paired with no
true mode (sweep: the x-z plane modes the magnet can excite). The script also prints the
acceptance figures of the updates and the end-to-end CLI times.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI (hopperid/cli.py), for every method

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.model import assemble, get_parameter, modal_analysis, set_parameters  # noqa: E402
from hopperid.modal.plscf import plscf_diagram, plscf_poles  # noqa: E402
from hopperid.modal.era import frf_to_irf  # noqa: E402
from hopperid.experiment.identify import identify_frf, identify_logs  # noqa: E402
from hopperid.experiment.update import update_from_identification  # noqa: E402
from tests.acceptance.rig_logs import SHARED, Campaign, modal_snr, true_modes  # noqa: E402

BAND = (2.0, 45.0)
#: The in-process timer: CPU time of this process by default (every method here runs in one
#: thread, and CPU time is what a shared machine's load does not inflate); --wall for wall.
clock = time.process_time
ORDERS = range(2, 41)
MATCH = 0.02
PER_SUPPORT = tuple(f"support.{n}.c_{a}" for n in range(1, 5) for a in "xyz") + (
    "support.b_x", "support.b_y", "support.b_z", "rod.c", "rod.b")


# ------------------------------------------------------------------ the peers

def excited_nominal_modes(model, input_vector: np.ndarray) -> list[int]:
    """Model-file modes a reference excites (relative modal participation > 1e-3)."""
    shapes = modal_analysis(assemble(model)).shapes
    part = np.abs(shapes.T @ input_vector)
    return [int(k) for k in np.flatnonzero(part > 1e-3 * part.max())]


def sdypy_poles(frf):
    """sdypy-EMA's LSCF poles over orders 2-40 (``pol_order_high=20``): the model object."""
    import sdypy.EMA as EMA

    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        model = EMA.Model(frf=frf.H[:, 0, :], freq=frf.frequency_hz, lower=BAND[0],
                          upper=BAND[1], pol_order_high=max(ORDERS) // 2, frf_form="accelerance")
        model.get_poles(method="lscf", show_progress=False)
    return model


def run_sdypy(frf, approx_hz: list[float]) -> tuple[np.ndarray, np.ndarray, float]:
    t0 = clock()
    model = sdypy_poles(frf)
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        model.select_closest_poles(approx_hz, f_window=1.0)
        model.get_constants(whose_poles="own")
    seconds = clock() - t0
    # a window with no stable pole gives 0; the same pole picked for two modes counts once
    picked = sorted({(float(f), float(z)) for f, z in zip(model.nat_freq, model.nat_xi) if f > 0})
    return np.array([p[0] for p in picked]), np.array([p[1] for p in picked]), seconds


def sdypy_poles_time(frf) -> float:
    """Seconds of sdypy-EMA's LSCF pole estimation alone (``get_poles``), orders 2-40."""
    t0 = clock()
    sdypy_poles(frf)
    return clock() - t0


def run_era(frf, order: int) -> tuple[np.ndarray, np.ndarray, float]:
    import control

    t0 = clock()
    time_s, irf = frf_to_irf(frf.frequency_hz, frf.H, BAND)
    dt = float(time_s[1] - time_s[0])
    sysd, _ = control.eigensys_realization(irf, order, dt=dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        poles = np.log(np.linalg.eigvals(np.asarray(sysd.A)).astype(complex)) / dt
    f, z = np.abs(poles) / (2 * np.pi), -poles.real / np.abs(poles)
    keep = (poles.imag > 0) & (f >= BAND[0]) & (f <= BAND[1]) & (z > 0) & (z < 0.3)
    order_ = np.argsort(f[keep])
    return f[keep][order_], z[keep][order_], clock() - t0


# ------------------------------------------------------------------ the table

def pair(f_est: np.ndarray, f_true: np.ndarray, modes: list[int]) -> dict[int, int]:
    """True mode -> estimate index, each estimate used once, nearest first, within MATCH."""
    pairs = sorted((abs(np.log(f_est[j] / f_true[k])), k, j)
                   for k in modes for j in range(len(f_est)))
    out, used = {}, set()
    for d, k, j in pairs:
        if d <= MATCH and k not in out and j not in used:
            out[k], used = j, used | {j}
    return out


def cells(f, z, truth, modes) -> tuple[list[str], int]:
    matched = pair(np.asarray(f), truth.frequency_hz, modes)
    row = []
    for k in range(len(truth.frequency_hz)):
        if k not in modes:
            row.append(f"{'':>17}")
        elif k in matched:
            j = matched[k]
            row.append(f"{100 * (f[j] / truth.frequency_hz[k] - 1):+8.3f} "
                       f"{100 * (z[j] / truth.damping_ratio[k] - 1):+7.2f}")
        else:
            row.append(f"{'missing':>17}")
    return row, len(f) - len(matched)


def print_table(title: str, truth, modes: list[int], rows: list[tuple]) -> None:
    print(f"\n== {title}\n   cells: frequency error %, damping-ratio error % (relative to the truth)")
    print(f"{'method':<26}" + "".join(f"{truth.frequency_hz[k]:>11.3f} Hz  " for k in
                                      range(len(truth.frequency_hz))) + "spurious  time [s]")
    print(f"{'':<26}" + "".join(f"{'z=' + format(100 * z, '.2f') + ' %':>15}  "
                                for z in truth.damping_ratio))
    for name, f, z, seconds, extra in rows:
        row, spurious = cells(np.asarray(f), np.asarray(z), truth, modes)
        print(f"{name:<26}" + "  ".join(row) + f"  {spurious + extra:>8}  {seconds:8.3f}")


def combine(per_test: list[tuple], owners: dict[int, int], truth, modes) -> tuple:
    """Peers over two tests: each true mode from the test that owns it; spurious summed."""
    f, z, seconds, spurious = [], [], 0.0, 0
    for t, (ft, zt, st, test_modes) in enumerate(per_test):
        seconds += st
        matched = pair(np.asarray(ft), truth.frequency_hz, test_modes)
        spurious += len(ft) - len(matched)
        for k, j in matched.items():
            if owners[k] == t:
                f.append(ft[j])
                z.append(zt[j])
    return np.array(f), np.array(z), seconds, spurious


def scenario(label: str, campaign: Campaign, names: list[str], setup: str):
    """Print the table of one scenario; return hopperid's Identification."""
    model = campaign.model
    truth = true_modes(model, campaign.truth(names[0]))
    t0 = clock()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ident = identify_logs([campaign.log(n) for n in names], campaign.setups[setup], model)
    t_hop = clock() - t0
    t0 = clock()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for test in ident.tests:
            identify_frf(test.frf, "plscf", BAND, ORDERS)
    t_modal = clock() - t0
    t0 = clock()
    for test in ident.tests:       # the pLSCF stabilization diagram alone, as sdypy's LSCF
        plscf_diagram(test.frf.frequency_hz, test.frf.H, band_hz=BAND, orders=ORDERS,
                      variance=2 * test.frf.H_variance)
    t_diagram = clock() - t0
    t_poles = t_sdypy_poles = np.inf      # pole estimation alone at sdypy's orders, best of 5
    for _ in range(5):
        t0 = clock()
        for test in ident.tests:
            plscf_poles(test.frf.frequency_hz, test.frf.H, range(2, max(ORDERS) + 1, 2),
                        band_hz=BAND, variance=2 * test.frf.H_variance)
        t_poles = min(t_poles, clock() - t0)
        t_sdypy_poles = min(t_sdypy_poles, sum(sdypy_poles_time(test.frf) for test in ident.tests))
    nominal = modal_analysis(assemble(model)).frequency_hz
    excited = [excited_nominal_modes(model, t.measurement.input_vectors[:, 0]) for t in ident.tests]
    modes = list(range(len(truth.frequency_hz))) if len(names) > 1 else \
        [int(k) for k in np.flatnonzero(truth.in_plane)]
    owners = {k: 0 if any(truth.nearest(nominal[j]) == k for j in excited[0]) else 1 for k in modes}
    hop_f = np.array([m.frequency_hz for m in ident.modes])
    hop_z = np.array([m.damping_ratio for m in ident.modes])
    rows = [("hopperid identify_logs", hop_f, hop_z, t_hop, 0),
            ("  (its modal step alone)", hop_f, hop_z, t_modal, 0),
            ("  (its pLSCF diagram alone)", hop_f, hop_z, t_diagram, 0),
            ("  (its pLSCF poles, even orders)", hop_f, hop_z, t_poles, 0)]
    sd, era40, era_n = [], [], []
    for test, ex in zip(ident.tests, excited):
        test_modes = sorted({truth.nearest(nominal[j]) for j in ex} & set(modes))
        sd.append((*run_sdypy(test.frf, [float(nominal[j]) for j in ex]), test_modes))
        era40.append((*run_era(test.frf, 40), test_modes))
        era_n.append((*run_era(test.frf, 2 * len(ex)), test_modes))
    orders_n = "+".join(str(2 * len(ex)) for ex in excited)
    peers = {"sdypy-EMA LSCF+LSFD": sd, "python-control ERA r=40": era40,
             f"python-control ERA r={orders_n}": era_n}
    rows += [(name, *combine(runs, owners, truth, modes)) for name, runs in peers.items()]
    if len(names) > 1:      # each peer on the hammer FRF alone, which excites every mode
        rows += [(f"{name.split(' r=')[0]} hammer only", *combine(runs[1:], {k: 0 for k in modes}, truth, modes))
                 for name, runs in list(peers.items())[:2]]
    print_table(label, truth, modes, rows)
    print("   time ratio, peer / hopperid's modal step (> 1: hopperid faster): " + ", ".join(
        f"{r[0]} {r[3] / t_modal:.2f}x" for r in rows[4:]))
    print(f"   pole estimation alone, orders 2-40 (even), best of 5: hopperid {1e3 * t_poles:.1f} ms, "
          f"sdypy-EMA get_poles {1e3 * t_sdypy_poles:.1f} ms")
    for n in ident.not_observed:
        print(f"   hopperid not observed: model mode {n['model_mode'] + 1} "
              f"({n['frequency_hz']:.2f} Hz): {n['reason']}")
    if len(names) == 1:
        weak = [k for k in modes if 10 < truth.frequency_hz[k] < 30]
        snr = [modal_snr(model, campaign.truth(names[0]), ident.tests[0].frf,
                         ident.tests[0].measurement, k) for k in weak]
        print("   per-line SNR of the weak modes: " + ", ".join(
            f"{truth.frequency_hz[k]:.2f} Hz: {s:.1f}" for k, s in zip(weak, snr)))
    return ident


# ------------------------------------------------------------------ update and CLI figures

def print_update(label: str, result, true: dict[str, float]) -> None:
    print(f"\n== update: {label}: converged {result.converged}, FRF error "
          f"{result.frf_error_db_before['all']:.2f} -> {result.frf_error_db_after['all']:.2f} dB")
    for name, p in result.parameters.items():
        std = f"{p.std:.3g}" if p.determined else "undetermined"
        print(f"   {name:<15} {p.value:12.6g}  true {true[name]:10.6g}  "
              f"{100 * (p.value / true[name] - 1):+8.3f} %  std {std}")
    for c in result.identifiability.undetermined:
        print(f"   not determined: {c.label} ({c.kind})")


def cli_times(campaign: Campaign, runs: int, out: Path) -> None:
    logs = [str(campaign.log("sweep")), str(campaign.log("hammer"))]
    setup = str(campaign.setup_path("bundled"))
    commands = {
        "hopperid identify": ["hopperid", "identify", *logs, "--setup", setup],
        "hopperid update (8 free)": ["hopperid", "update", *logs, "--setup", setup, "--free",
                                     ",".join(SHARED), "--out", str(out / "updated.toml")],
    }
    if runs < 1:
        return
    print("\n== end to end (subprocess, start-up included), two 60 s logs")
    for name, argv in commands.items():
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        print(f"   {name:<26} " + ", ".join(f"{t:.2f}" for t in times) + f" s (best {min(times):.2f} s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli-runs", type=int, default=3, help="runs of each CLI command")
    parser.add_argument("--wall", action="store_true", help="time in-process steps by wall clock, not CPU time")
    args = parser.parse_args()
    global clock
    clock = time.perf_counter if args.wall else time.process_time
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; in-process times are "
          f"{'wall' if args.wall else 'CPU'} seconds")
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Campaign(Path(tmp))
        scenario("60 s sweep alone, bundled noise, 0.5 N", campaign, ["sweep"], "bundled")
        scenario("60 s sweep alone, low-noise setup, 2 N", campaign, ["quiet_sweep"], "quiet")
        both = scenario("60 s sweep + 120 s hammer (10 impacts)", campaign, ["sweep", "hammer"], "bundled")
        true = dict(campaign.truth("hammer").true_parameters)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = clock()
            result = update_from_identification(both, campaign.model, list(SHARED))
            print_update(f"8 shared parameters, sweep + hammer ({clock() - t0:.2f} s)",
                         result, true)
            sweep = identify_logs([campaign.log("sweep")], campaign.setups["bundled"], campaign.model)
            print_update("8 shared parameters, sweep alone",
                         update_from_identification(sweep, campaign.model, list(SHARED)), true)
            soft = identify_logs([campaign.log("soft_sweep"), campaign.log("soft_hammer")],
                                 campaign.setups["bundled"], campaign.model)
            soft_model = set_parameters(campaign.model, campaign.truth("soft_hammer").true_parameters)
            print_update("per-support stiffnesses, support 3 30 % softer in z",
                         update_from_identification(soft, campaign.model, list(PER_SUPPORT)),
                         {n: get_parameter(soft_model, n) for n in PER_SUPPORT})
        cli_times(campaign, args.cli_runs, Path(tmp))


if __name__ == "__main__":
    main()
