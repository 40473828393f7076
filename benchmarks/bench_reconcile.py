"""Speed of ``hopperid update`` on two 60 s logs (200 Hz sweep + hammer), 8 shared
parameters, with the measurement-error model (18 channel gains, 6 sensor delays), gross-
error detection and the jackknife std, against the same update with exact channels and
no detection (the obvious alternative), in one process. Wall time of the whole command
(reading, FRF estimation, update), best of 3.

Run: ``python benchmarks/bench_reconcile.py`` (the machine is shared: timings are
pessimistic when other jobs run).
"""

from __future__ import annotations

import contextlib
import io
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_updating import _best  # noqa: E402  (benchmarks/ is on sys.path when run)
from hopperid.cli import main as cli  # noqa: E402
from hopperid.ingest import load_setup  # noqa: E402
from hopperid.model import read_model  # noqa: E402
from hopperid.experiment.update import update_from_logs  # noqa: E402
from hopperid.updating import ReconcileOptions  # noqa: E402
from tests.acceptance.coverage import MODEL_FILE, SHARED, _setup_path, logs, rig  # noqa: E402


def main() -> None:
    """Print the timings."""
    r = rig(0, faulty=True)
    paths = [str(p) for p in logs(r)]
    out = Path("/tmp/hopperid-bench-reconcile.toml")
    args = ["update", *paths, "--setup", str(_setup_path()), "--model", str(MODEL_FILE),
            "--free", ",".join(SHARED), "--out", str(out)]

    def command():
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            assert cli(args) == 0

    model, setup = read_model(MODEL_FILE), load_setup(_setup_path())

    def plain():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            update_from_logs(paths, setup, model, list(SHARED), tolerances=None,
                             reconcile=ReconcileOptions(gross_errors=False))

    t_cli = _best(command)
    t_plain = _best(plain)
    print(f"hopperid update, two 60 s logs, 8 parameters + 24 nuisance terms, gross-error "
          f"detection, jackknife std: {t_cli:.2f} s wall (best of 3)")
    print(f"same logs, exact channels, no detection (update_from_logs):        {t_plain:.2f} s"
          f"  -> ratio {t_cli / t_plain:.2f}")
    print("(2-core machine shared with other jobs: timings are pessimistic)")


if __name__ == "__main__":
    main()
