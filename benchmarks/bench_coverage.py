"""Coverage of the update's reported std against the truth over virtual rigs (issue 11).

Rigs: ``--clean`` rigs with perfect sensors, ``--faulty`` rigs with lab faults and
``--model-form`` rigs whose truth the nominal model cannot reach (a 3-10 kg load in the
hopper, a rod 12 % heavier; :mod:`tests.acceptance.coverage`), true shared parameters within
+-8 %, a 60 s sweep and a 60 s hammer test at 200 Hz each, the 8 shared parameters free
(model-form rigs: with the nominal model, then with the missing mass free as well). Prints |error|/std per
(parameter, rig), the coverage summary, the faulty rigs' verdicts and the update's wall
time per rig. Logs are cached (``$HOPPERID_COVERAGE_CACHE``).

Run: ``python benchmarks/bench_coverage.py --clean 8 --faulty 4 --model-form 4``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.acceptance.coverage import LOADED_MODEL_FILE, SHARED, coverage, logs, \
    model_form_rig, rig, update_rig  # noqa: E402


def _row(outcome, seconds: float) -> str:
    z = " ".join(f"{abs(outcome.z[n]):6.2f}" for n in SHARED)
    worst = max(SHARED, key=lambda n: abs(outcome.relative_error[n]) if n.split(".")[1][0] == "c" else 0)
    return (f"{outcome.rig.name:<10} {z}   {100 * outcome.relative_error[worst]:+.2f} % "
            f"({worst})  {seconds:4.1f} s")


def _model_form(rigs) -> dict[str, list]:
    """Each model-form rig updated with the nominal model, then with its mass free."""
    out: dict[str, list] = {"model-form, nominal model": [], "model-form, mass free": []}
    for r in rigs:
        logs(r)
        t0 = time.perf_counter()
        nominal = update_rig(r)
        mass = "fill.m" if r.form == "load" else "rod.m"
        freed = (update_rig(r, SHARED + (mass,), LOADED_MODEL_FILE) if r.form == "load"
                 else update_rig(r, SHARED + (mass,)))
        seconds = time.perf_counter() - t0
        res = nominal.result
        named = [c.name for c in res.diagnosis.candidates][:2]
        blamed = [*res.flagged_channels, *(e.channel for e in res.exclusions if e.sensor_fault)]
        print(f"{r.name:<10} truth {mass}={r.true[mass]:.4g}: status {res.status}, named "
              f"{named}, blamed {blamed or 'none'}; freed: {mass} "
              f"{100 * freed.relative_error[mass]:+.2f} % ({freed.z[mass]:+.1f} std), status "
              f"{freed.result.status}; both updates {seconds:.1f} s", flush=True)
        print(_row(nominal, 0.0))
        out["model-form, nominal model"].append(nominal)
        out["model-form, mass free"].append(freed)
    return out if rigs else {}


def main() -> None:
    """Run the rigs and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clean", type=int, default=8)
    ap.add_argument("--faulty", type=int, default=4)
    ap.add_argument("--model-form", type=int, default=4)
    ap.add_argument("--panel-hz", type=float, default=None,
                    help="the faulty rigs' panel frequency [Hz] (default: drawn in 25-43 Hz)")
    args = ap.parse_args()
    rigs = [rig(s) for s in range(args.clean)] + [rig(s, True, args.panel_hz)
                                                  for s in range(args.faulty)]
    form = [model_form_rig(s) for s in range(args.model_form)]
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
    groups |= _model_form(form)
    for name, outcomes in groups.items():
        if outcomes:
            c = coverage(outcomes)
            stiff = max(abs(o.relative_error[n]) for o in outcomes for n in SHARED if ".c" in n)
            print(f"{name}: {100 * c['within_2_std']:.0f} % of {c['n']} errors within 2 std, "
                  f"median |error|/std {c['median_abs_z']:.2f}, max {c['max_abs_z']:.1f}; "
                  f"worst stiffness error {100 * stiff:.2f} %")
    for o in groups["faulty"]:
        blamed = [*o.result.flagged_channels,
                  *(e.channel for e in o.result.exclusions if e.sensor_fault)]
        named = [f"{e.channel} {e.peak_hz:.1f} Hz" for e in o.result.exclusions
                 if e.kind == "local-resonance"]
        print(f"\n{o.rig.name} (panel {o.rig.faults.panel}): local resonances named {named}, "
              f"sensor faults {blamed or 'none'}, status {o.result.status}\n  {o.result.verdict}")
    print(f"\n(np {np.__version__}; timings on a shared 2-core machine are pessimistic)")


if __name__ == "__main__":
    main()
