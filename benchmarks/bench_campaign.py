"""Campaign of N real tests: Dask local cluster (2 workers) vs serial.

Run: ``python benchmarks/bench_campaign.py [--tests 12] [--no-plots]``

Each test is a 50 s hammer log of the virtual rig with its support stiffnesses softened by
3 % per test (simulated once with fixed seeds and kept in the rig-log cache,
``tests/pipeline/conftest.py``), run through the real stages (ingest, FRF, pLSCF, update)
and written out: results files, report.md and (unless ``--no-plots``) its plots. One log is
broken on purpose. Prints the wall times, the speed ratio, and whether the two runs agree
(the table and every test's document but its creation time, and arrays).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"     # one BLAS thread per process: Dask and serial compute alike

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hopperid.pipeline.campaign import run_campaign  # noqa: E402
from tests.acceptance.rig_logs import Campaign  # noqa: E402
from tests.pipeline.conftest import write_campaign  # noqa: E402
from tests.pipeline.test_campaign import assert_same_campaign  # noqa: E402


def dask_vs_serial(path: Path, root: Path, workers: int, **kw):
    """Run the campaign on a local Dask cluster, then serially; check they agree.

    Returns ``(dask, serial, dask_seconds, serial_seconds)``.
    """
    t0 = time.perf_counter()
    dask = run_campaign(path, root / "dask", workers=workers, **kw)
    t1 = time.perf_counter()
    serial = run_campaign(path, root / "serial", serial=True, **kw)
    t2 = time.perf_counter()
    assert_same_campaign(dask, serial)
    return dask, serial, t1 - t0, t2 - t1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tests", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        scales = [0.97 ** i for i in range(args.tests)]
        (root / "rig").mkdir()
        rig = Campaign(root / "rig")
        path = write_campaign(root / "project", rig, scales, broken=args.tests // 3)
        kw = dict(use_cache=False, plots=not args.no_plots)
        dask, serial, t_dask, t_serial = dask_vs_serial(path, root, args.workers, **kw)
    per_test = sum(r.seconds for r in serial.records) / len(serial.records)
    print(f"{args.tests} tests (plots={not args.no_plots}), "
          f"{per_test:.2f} s per test serially")
    print(f"dask, local cluster of {args.workers} workers (incl. start-up): {t_dask:.1f} s")
    print(f"serial: {t_serial:.1f} s")
    print(f"speed ratio serial/dask: {t_serial / t_dask:.2f}")
    print(f"failed: {[r.name for r in dask.failed]}; results identical: yes")


if __name__ == "__main__":
    main()
