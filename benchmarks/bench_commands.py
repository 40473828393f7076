"""End-to-end command benchmark on two 1 kHz ROS 2 logs (sweep + hammer, 60 s, 420,000
messages each): ``hopperid identify``, ``hopperid update`` and ``hopperid run``.

    python benchmarks/bench_commands.py [--runs 5] [--skip-run] [--skip-update] [--commands-only]

Simulates the logs with ``hopperid simulate`` (1 kHz, 60 s, seeds 1 and 2) into a temporary
folder, then times each command as a subprocess (start-up included) in ``--runs`` rounds,
each round also running the reference workload (:data:`REFERENCE`, a fixed numpy FFT loop
of about 1 s); it prints the median wall time and the median of the rounds' ratios to the
reference (the figure that holds on a loaded machine):

- ``identify`` and ``update`` (8 parameters), cold (an empty decoded-log cache: the logs are
  decoded) and warm (the cache holds them: what a second command on the same logs pays);
- ``run pipelines/scaled_hopper.toml`` on the bundled 200 Hz sample logs, from its result
  cache (outputs up to date) and with ``--no-cache``;
- ``python -c pass`` in the same rounds; the machine's load is printed.

In process, it also splits ``identify_logs`` into reading and the rest, ``hopperid update``'s
work after reading into the FRFs and the update itself, and times the LSFD
least squares (:func:`hopperid.modal.lsfd.solve_real`) against the obvious alternative,
``numpy.linalg.lstsq`` on each channel's real design, printing the largest coefficient
difference beside the ratio. The identification's accuracy against sdypy-EMA and
python-control's ERA is in ``bench_identify.py``; the update against finite differences in
``bench_updating.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI does (hopperid/cli.py); before numpy

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hopperid.ingest import load_setup, read_log  # noqa: E402
from hopperid.model import read_model  # noqa: E402
from hopperid.modal.lsfd import real_basis, solve_real  # noqa: E402
from hopperid.experiment.identify import identify_recordings  # noqa: E402

MODEL = ROOT / "data" / "models" / "scaled_hopper.toml"
SETUP = ROOT / "data" / "setup.toml"
FREE = "support.c_x,support.c_y,support.c_z,support.b_x,support.b_y,support.b_z,rod.c,rod.b"


def hopperid(*args: str) -> list[str]:
    return [sys.executable, "-m", "hopperid", *args]


def wall(argv: list[str], env: dict[str, str]) -> float:
    t = time.perf_counter()
    out = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, env=env)
    if out.returncode not in (0, 1):  # update exits 1 when the verdict is not clean
        raise RuntimeError(f"{' '.join(argv)} failed ({out.returncode}): {out.stderr[-2000:]}")
    return time.perf_counter() - t


def simulate(folder: Path) -> list[Path]:
    logs = []
    for test, seed in (("chirp", 1), ("hammer", 2)):
        path = folder / f"{test}.mcap"
        subprocess.run(hopperid("simulate", str(MODEL), "--setup", str(SETUP), "--test", test, "--duration-s", "60",
                                "--rate-hz", "1000", "--seed", str(seed), "--out", str(path)),
                       check=True, capture_output=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        logs.append(path)
    return logs


#: The reference workload: a fixed numpy FFT loop (45 real FFTs of 2^20 samples, about 1 s
#: on an idle core of this machine), run as a subprocess in the same rounds as the commands,
#: so that a ratio to it holds on a loaded, shared machine where wall times do not.
REFERENCE = ("import numpy as np; x = np.random.default_rng(0).standard_normal(2 ** 20)\n"
             "for _ in range(45): np.fft.rfft(x)")


def command_times(logs: list[Path], tmp: Path, runs: int, with_run: bool, with_update: bool = True) -> None:
    """Each command and the reference workload once per round, ``runs`` rounds; the median
    wall time and the median of each round's ratio to that round's reference."""
    base = {**os.environ, "PYTHONPATH": str(ROOT)}
    names = [str(p) for p in logs]
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "identify": hopperid("identify", *names, "--setup", str(SETUP)),
        "update (8 parameters)": hopperid("update", *names, "--setup", str(SETUP), "--free", FREE,
                                          "--out", str(tmp / "updated.toml")),
    }
    if not with_update:
        commands.pop("update (8 parameters)")
    if with_run:
        wall(hopperid("run", "pipelines/scaled_hopper.toml", "--out", str(tmp / "cached")), base)  # fills the cache
    rounds: list[dict[str, float]] = []
    for k in range(runs):
        t = {"reference": wall([sys.executable, "-c", REFERENCE], base)}
        for name, argv in commands.items():
            env = {**base, "HOPPERID_LOG_CACHE": str(tmp / f"cache-{name[:8]}-{k}")}
            (tmp / "updated.toml").unlink(missing_ok=True)
            t[f"{name} cold"] = wall(argv, env)
            (tmp / "updated.toml").unlink(missing_ok=True)
            t[f"{name} warm"] = wall(argv, env)
        if with_run:
            t["run scaled_hopper, cached"] = wall(hopperid("run", "pipelines/scaled_hopper.toml", "--out",
                                                           str(tmp / "cached")), base)
            t["run scaled_hopper --no-cache"] = wall(hopperid("run", "pipelines/scaled_hopper.toml", "--no-cache",
                                                              "--out", str(tmp / f"run{k}")), base)
        rounds.append(t)
    print(f"\n{'command (median of %d rounds)' % runs:<34} {'wall s':>7} {'x reference':>12}  (per-round ratios)")
    for name in rounds[0]:
        ratios = [r[name] / r["reference"] for r in rounds]
        print(f"{name:<34} {statistics.median(r[name] for r in rounds):7.2f} {statistics.median(ratios):12.2f}  "
              f"({', '.join(f'{x:.2f}' for x in ratios)})")
    print("reference: a fixed numpy FFT loop (45 rfft of 2^20 samples) in a subprocess; cold: logs decoded; "
          "warm: from the decoded-log cache. Goals: identify and update <= 2.5x the reference, "
          f"a cached run < 1 s. Load average now {os.getloadavg()[0]:.2f}")


def in_process(logs: list[Path], runs: int) -> None:
    setup, model = load_setup(SETUP), read_model(MODEL)
    t = time.perf_counter()
    recordings = [read_log(p) for p in logs]
    t_read = time.perf_counter() - t
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            identify_recordings(recordings, setup, model)
            times.append(time.perf_counter() - t)
    n = sum(s.samples for r in recordings for s in r.streams)
    print(f"\nin process: reading both logs {t_read:.2f} s ({n / t_read / 1e6:.2f} M msg/s); "
          f"FRFs + pLSCF + selection + refinement + LSFD {min(times):.2f} s (best of {runs})")


def update_in_process(logs: list[Path], runs: int) -> None:
    """``hopperid update``'s work after reading: measurements and FRFs, then the update (8
    parameters, 18 gains, 6 delays), best of ``runs``."""
    from hopperid.experiment.quality import screened_frf
    from hopperid.experiment.update import tolerances, update_from_measurements
    from hopperid.measurement.measurement import measurement_from_recording
    from hopperid.model import assemble, build_basis

    setup, model = load_setup(SETUP), read_model(MODEL)
    recordings = [read_log(p) for p in logs]
    basis = build_basis(model)
    lm = assemble(model, basis)
    t_frf, t_update = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(runs):
            t = time.perf_counter()
            pairs = []
            for rec in recordings:
                m = measurement_from_recording(rec, setup, model, basis.chain, "interpolate")
                pairs.append((m, screened_frf(m, lm, (2.0, 45.0), "auto")[1]))
            t_frf.append(time.perf_counter() - t)
            t = time.perf_counter()
            result = update_from_measurements(pairs, model, FREE.split(","), band_hz=(2.0, 45.0),
                                              tolerances=tolerances(setup))
            t_update.append(time.perf_counter() - t)
    print(f"\nupdate in process: measurements + FRFs {min(t_frf):.2f} s, update_model "
          f"{min(t_update):.2f} s ({len(result.history)} evaluations, {result.status}; "
          f"best of {runs})")


def lsfd_solve(runs: int) -> None:
    rng = np.random.default_rng(0)
    n_f, n_ch = 2580, 18  # 2-45 Hz at 1/60 Hz; 6 triaxial sensors
    omega = 2 * np.pi * np.linspace(2, 45, n_f)
    poles = 2 * np.pi * np.array([6.0, 10.4, 12.6, 15.0, 17.9, 20.2, 34.6]) * (-0.02 + 1j)
    B = real_basis(omega, poles)
    H = (rng.standard_normal((n_ch, 1, B.shape[1])) @ B.T[None]) + 0.01 * rng.standard_normal((n_ch, 1, n_f))
    w = 0.5 + rng.random((n_ch, 1, n_f))

    def lstsq() -> np.ndarray:
        out = np.empty((n_ch, 1, B.shape[1]))
        for o in range(n_ch):
            A = w[o, 0, :, None] * B
            A = np.concatenate([A.real, A.imag])
            y = w[o, 0] * H[o, 0]
            out[o, 0] = np.linalg.lstsq(A, np.concatenate([y.real, y.imag]), rcond=None)[0]
        return out

    def best(fn) -> tuple[float, np.ndarray]:
        ts, res = [], None
        for _ in range(runs):
            t = time.perf_counter()
            res = fn()
            ts.append(time.perf_counter() - t)
        return min(ts), res

    t_ours, (c, _, _) = best(lambda: solve_real(B, H, w))
    t_ref, c_ref = best(lstsq)
    diff = np.max(np.abs(c - c_ref)) / np.max(np.abs(c_ref))
    print(f"\nLSFD least squares, {n_ch} channels x {n_f} lines x {B.shape[1]} columns: solve_real {1e3 * t_ours:.1f} ms, "
          f"numpy.linalg.lstsq per channel {1e3 * t_ref:.1f} ms: {t_ref / t_ours:.1f}x; "
          f"largest relative coefficient difference {diff:.1e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--skip-run", action="store_true", help="leave out hopperid run (plots and review: issues 14, 18)")
    parser.add_argument("--skip-update", action="store_true", help="leave out hopperid update")
    parser.add_argument("--commands-only", action="store_true", help="only the commands against the reference")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (a shared machine: compare the ratios)")
    tmp = Path(tempfile.mkdtemp())
    logs = simulate(tmp)
    print(f"logs: {', '.join(f'{p.name} {p.stat().st_size / 1e6:.1f} MB' for p in logs)}")
    if not args.commands_only:
        lsfd_solve(args.runs)
        in_process(logs, args.runs)
        update_in_process(logs, args.runs)
    command_times(logs, tmp, args.runs, not args.skip_run, not args.skip_update)


if __name__ == "__main__":
    main()
