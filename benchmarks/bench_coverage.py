"""Coverage of the update's reported std against the truth over virtual rigs (issue 11).

Rigs: ``--clean`` rigs with perfect sensors and ``--faulty`` rigs with lab faults
(:mod:`tests.acceptance.coverage`), true shared parameters within +-8 %, a 60 s sweep and
a 60 s hammer test at 200 Hz each, the 8 shared parameters free. Prints |error|/std per
(parameter, rig), the coverage summary, the faulty rigs' verdicts and the update's wall
time per rig. Logs are cached (``$HOPPERID_COVERAGE_CACHE``).

Run: ``python benchmarks/bench_coverage.py --clean 8 --faulty 4``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.acceptance.coverage import SHARED, coverage, logs, rig, update_rig  # noqa: E402


def _row(outcome, seconds: float) -> str:
    z = " ".join(f"{abs(outcome.z[n]):6.2f}" for n in SHARED)
    worst = max(SHARED, key=lambda n: abs(outcome.relative_error[n]) if n.split(".")[1][0] == "c" else 0)
    return (f"{outcome.rig.name:<10} {z}   {100 * outcome.relative_error[worst]:+.2f} % "
            f"({worst})  {seconds:4.1f} s")


def main() -> None:
    """Run the rigs and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clean", type=int, default=8)
    ap.add_argument("--faulty", type=int, default=4)
    args = ap.parse_args()
    rigs = [rig(s) for s in range(args.clean)] + [rig(s, True) for s in range(args.faulty)]
    print(f"{'rig':<10} " + " ".join(f"{n.split('.')[-1]:>6}" for n in SHARED)
          + "   worst stiffness error, update time   (|error|/std per parameter)")
    groups: dict[str, list] = {"clean": [], "faulty": []}
    for r in rigs:
        logs(r)
        t0 = time.perf_counter()
        outcome = update_rig(r)
        seconds = time.perf_counter() - t0
        groups["faulty" if r.faults.any else "clean"].append(outcome)
        print(_row(outcome, seconds), flush=True)
    for name, outcomes in groups.items():
        if outcomes:
            c = coverage(outcomes)
            stiff = max(abs(o.relative_error[n]) for o in outcomes for n in SHARED if ".c" in n)
            print(f"{name}: {100 * c['within_2_std']:.0f} % of {c['n']} errors within 2 std, "
                  f"median |error|/std {c['median_abs_z']:.2f}, max {c['max_abs_z']:.1f}; "
                  f"worst stiffness error {100 * stiff:.2f} %")
    for o in groups["faulty"]:
        print(f"\n{o.rig.name} (panel {o.rig.faults.panel}):\n  {o.result.verdict}")
    print(f"\n(np {np.__version__}; timings on a shared 2-core machine are pessimistic)")


if __name__ == "__main__":
    main()
