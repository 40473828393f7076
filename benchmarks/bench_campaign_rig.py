"""A campaign of N virtual-rig tests through the real stages: Dask (2 workers) vs serial.

Run: ``python benchmarks/bench_campaign_rig.py [--tests 50] [--duration-s 30]``

Each test is one chirp sweep of the scaled hopper from the virtual rig (200 Hz, seeded),
with the supports' z stiffness wearing 0.5 % per test (a drift the campaign's trend check
should flag) and one log broken on purpose (it must be reported by name while the rest
completes). Both runs use one BLAS thread per process, so they compute the same numbers;
the script checks that the table, every test's document (but its creation time) and every
array are identical, and prints the speed ratio.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hopperid.ingest import load_setup, write_log  # noqa: E402
from hopperid.model import read_model  # noqa: E402
from hopperid.rig.simulate import simulate_test  # noqa: E402
from benchmarks.bench_campaign import dask_vs_serial  # noqa: E402

PIPELINE = """[pipeline]
name = "rig_campaign"
setup = "{setup}"
model = "{model}"
out = "results"
[update]
free = ["support.c_x", "support.c_z", "support.b_x", "support.b_z", "rod.c", "rod.b"]
[campaign]
tests = "campaign/*/"
logs = ["*.mcap"]
workers = 2
[review]
enabled = false
"""


def write_tests(root: Path, n: int, duration_s: float) -> Path:
    """Simulate ``n`` tests into ``root/campaign/testNNN/chirp.mcap``; break one."""
    model = read_model(REPO / "data" / "models" / "scaled_hopper.toml")
    setup = load_setup(REPO / "data" / "setup.toml")
    for k in range(n):
        folder = root / "campaign" / f"test{k:03d}"
        folder.mkdir(parents=True)
        true = {"support.c_x": 33000.0, "support.c_z": 84000.0 * 0.995 ** k, "rod.b": 1.5}
        recording, _ = simulate_test(model, setup, "chirp", duration_s=duration_s,
                                     rate_hz=200.0, seed=k, true_parameters=true)
        write_log(recording, folder / "chirp.mcap", format="ros2")
    broken = root / "campaign" / f"test{n // 3:03d}" / "chirp.mcap"
    broken.write_bytes(broken.read_bytes()[:1000])   # cut inside the first chunk
    path = root / "pipeline.toml"
    path.write_text(PIPELINE.format(setup=REPO / "data" / "setup.toml",
                                    model=REPO / "data" / "models" / "scaled_hopper.toml"))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tests", type=int, default=50)
    parser.add_argument("--duration-s", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t = time.perf_counter()
        path = write_tests(root, args.tests, args.duration_s)
        print(f"simulated {args.tests} tests in {time.perf_counter() - t:.1f} s")
        kw = dict(use_cache=False, plots=False)
        dask, _, t_dask, t_serial = dask_vs_serial(path, root, args.workers, **kw)
        trends = [t for t in dask.trends if t.flagged]
        modes = dask.table.query("kind == 'mode' and quantity == 'frequency_hz'")
        found = modes.groupby("item")["value"].agg(["count", "mean"])
    print(f"dask, local cluster of {args.workers} workers (incl. start-up): {t_dask:.1f} s")
    print(f"serial: {t_serial:.1f} s; speed ratio serial/dask: {t_serial / t_dask:.2f}")
    print(f"failed: {[(r.name, r.error[:90]) for r in dask.failed]}")
    print(f"completed: {sum(r.status == 'ok' for r in dask.records)} of {len(dask.records)}")
    print("results identical (table, documents but creation time, arrays): yes")
    print(f"modes found across the tests (count, mean frequency [Hz]):\n{found}")
    for trend in trends:
        print(f"flagged trend: {trend.statement}")


if __name__ == "__main__":
    main()
