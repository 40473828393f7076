"""A :class:`~hopperid.design.propose.Design` as a JSON document and as plain text."""

from __future__ import annotations

from typing import Any

import numpy as np

from hopperid.design.problem import Criteria, ModeSet
from hopperid.design.propose import Design
from hopperid.design.solve import Constraint, constraints_at
from hopperid.model.criterion import judge

#: Frequencies of the forced response listed in the document: band edges and centre.
LISTED = (0.0, 0.5, 1.0)


def modes_document(modes: ModeSet, criteria: Criteria) -> list[dict[str, Any]]:
    """One entry per mode, judged by the one criterion (:func:`hopperid.model.criterion.judge`,
    without the design's margins, as ``hopperid modes`` judges it): frequency, damping,
    decay rate, side, clear, settles, and the slacks [log units]."""
    return [{"mode": v.mode, "frequency_hz": v.frequency_hz, "damping_ratio": v.damping_ratio,
             "decay_rate_1_s": float(r), "side": v.side if v.clear or v.side == "inside"
             else "too close", "clear": v.clear, "settles": v.settles,
             "clearance_slack": _finite(v.clearance_slack), "settle_slack": _finite(v.settle_slack)}
            for v, r in zip(judge(modes.frequency_hz, modes.damping_ratio, criteria.criterion),
                            modes.decay_rate)]


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _constraint(c: Constraint) -> dict[str, Any]:
    return {"kind": c.kind, "mode": c.mode, "slack": _finite(c.slack), "text": c.text,
            "condition": dict(c.condition)}


def _operating(d: Design) -> dict[str, Any] | None:
    o = d.operating
    if o is None:
        return None
    g = o.grid
    return {"ranges": {a.name: [a.low, a.high] for a in g.across},
            "grid": {a.name: [float(v) for v in axis] for a, axis in zip(g.across, g.axes)},
            "conditions": len(g.conditions), "unresolved_intervals": g.unresolved,
            "refinement_passes": g.passes, "rounds": o.rounds,
            "method": "every slack checked at the grid points; an interval is accepted when "
                      "its slope bound (1.5 x the largest |d slack / d w| at its ends and "
                      "midpoint) keeps every slack met inside (docs/criterion.md)",
            "worst": [_constraint(c) for c in o.worst],
            "lightest": modes_document(o.modes[0], d.criteria),
            "heaviest": modes_document(o.modes[-1], d.criteria)}


def _closest(d: Design) -> str:
    if d.feasible:
        return ""
    if d.binding.kind == "robustness":
        return d.binding.text
    worst = min(constraints_at(d.modes, d.criteria), key=lambda c: c.slack)
    return (f"the closest attempt misses its limits (with the {100 * d.criteria.limit_margin:g} % "
            f"margin) by {100 * d.worst_violation:.1f} % at worst ({worst.text})")


def _proposal(d: Design) -> dict[str, Any]:
    at_bound = [n for n, v, lo, hi in zip(d.names, d.proposal, d.lower, d.upper)
                if np.isclose(v, lo, rtol=1e-6) or np.isclose(v, hi, rtol=1e-6)]
    doc = {"parameters": dict(zip(d.names, map(float, d.proposal))),
           "initial": dict(zip(d.names, map(float, d.initial))),
           "ratio": {n: float(v / v0) for n, v, v0 in zip(d.names, d.proposal, d.initial)},
           "bounds": {n: [float(lo), float(hi)] for n, lo, hi in zip(d.names, d.lower, d.upper)},
           "at_bound": at_bound,
           "log_change": float(np.sqrt(np.sum(np.log(d.proposal / d.initial) ** 2)))}
    if d.parts is not None:
        doc["parts"] = {"+".join(slot): part for slot, part in zip(d.parts.slots, d.parts.parts)}
        doc["assignments_searched"] = d.parts.assignments
        doc["assignments_outside_bounds"] = d.parts.excluded
    return doc


def _response(d: Design) -> dict[str, Any] | None:
    r = d.response
    if r is None:
        return None
    idx = sorted({int(round(x * (len(r.frequency_hz) - 1))) for x in LISTED})
    return {"excitation": r.excitation, "units": "m/N for translations, rad/N for rotations",
            "frequency_hz": [float(r.frequency_hz[i]) for i in idx],
            "before": {c: [float(r.before[k, i]) for i in idx] for k, c in enumerate(r.coordinates)},
            "after": {c: [float(r.after[k, i]) for i in idx] for k, c in enumerate(r.coordinates)},
            "peak_in_band": {w: dict(zip(r.coordinates, map(float, r.peak(w))))
                             for w in ("before", "after")}}


def _robust(d: Design) -> dict[str, Any] | None:
    if d.robust is None and (d.parts is None or d.parts.probability is None):
        return None
    p = d.robust.probability if d.robust is not None else d.parts.probability
    doc = {"probability": p.probability, "standard_error": p.standard_error,
           "lower_bound": p.lower_bound, "clear_probability": p.clear_probability,
           "settle_probability": p.settle_probability, "samples": p.samples, "seed": p.seed,
           "target": 0.95, "met": bool(p.lower_bound >= 0.95)}
    if d.robust is not None:
        doc.update(margin=d.robust.margin, uncertain_parameters=list(d.robust.uncertainty.names),
                   skipped=list(d.robust.uncertainty.skipped),
                   source=d.robust.uncertainty.source)
    return doc


def design_json(d: Design) -> dict[str, Any]:
    """The ``hopperid design --json`` document (schema in docs/design.md)."""
    c = d.criteria
    s = d.sensitivity
    return {
        "feasible": bool(d.feasible),
        "criteria": {"operating_hz": list(c.band_hz), "clearance": c.clearance,
                     "settle_s": c.settle_s, "below_limit_hz": c.criterion.below_hz,
                     "above_limit_hz": c.criterion.above_hz,
                     "decay_rate_required_1_s": c.criterion.decay_rate_1_s,
                     "margin": c.limit_margin, "definition": "docs/criterion.md"},
        "proposal": _proposal(d),
        "modes": modes_document(d.modes, c),
        "modes_before": modes_document(d.modes_before, c),
        "binding": d.binding.text,
        "binding_constraint": _constraint(d.binding),
        "on_limit": "ON ITS LIMIT" in d.binding.text,
        "worst_violation": float(d.worst_violation),
        "closest_attempt": _closest(d),
        "sensitivity": {"parameters": list(s.names),
                        "frequency_hz_per_log": s.frequency_hz.tolist(),
                        "damping_ratio_per_log": s.damping_ratio.tolist()},
        "forced_response": _response(d),
        "robust": _robust(d),
        "search": {"modes_below": d.below, "solves": d.solves},
        "across": _operating(d),
    }


def _mode_lines(doc: dict[str, Any]) -> list[str]:
    lines = [f"{'mode':>4} {'before [Hz]':>11} {'zeta':>6} {'after [Hz]':>10} {'zeta':>6} "
             f"{'decay [1/s]':>11}  verdict"]
    for a, b in zip(doc["modes_before"], doc["modes"]):
        verdict = ("clear" if b["clear"] else "NOT CLEAR") + (
            "" if doc["criteria"]["settle_s"] is None else
            ", settles" if b["settles"] else ", TOO SLOW")
        lines.append(f"{b['mode']:>4} {a['frequency_hz']:>11.3f} {100 * a['damping_ratio']:>5.1f}% "
                     f"{b['frequency_hz']:>10.3f} {100 * b['damping_ratio']:>5.1f}% "
                     f"{b['decay_rate_1_s']:>11.3f}  {verdict} ({b['side']})")
    return lines


def design_text(d: Design) -> str:
    """The plain summary ``hopperid design`` prints."""
    doc = design_json(d)
    c = doc["criteria"]
    lo, hi = c["operating_hz"]
    head = [f"operating band {lo:g}-{hi:g} Hz, clearance {100 * c['clearance']:g} %, margin "
            f"{100 * c['margin']:g} % off each limit: modes "
            f"<= {c['below_limit_hz']:.2f} Hz or >= {c['above_limit_hz']:.2f} Hz"
            + ("" if c["settle_s"] is None else
               f"; settle to 5 % in {c['settle_s']:g} s: decay >= {c['decay_rate_required_1_s']:.3f} 1/s")]
    verdict = "FEASIBLE" if d.feasible else "NOT FEASIBLE"
    head.append(f"{verdict}; binding: {doc['binding']}")
    if doc["closest_attempt"]:
        head.append(doc["closest_attempt"])
    params = [f"{'parameter':<16} {'model':>12} {'proposal':>12} {'ratio':>7}"]
    for n in d.names:
        p = doc["proposal"]
        mark = "  (at bound)" if n in p["at_bound"] else ""
        params.append(f"{n:<16} {p['initial'][n]:>12.5g} {p['parameters'][n]:>12.5g} "
                      f"{p['ratio'][n]:>7.3f}{mark}")
    for slot, part in doc["proposal"].get("parts", {}).items():
        params.append(f"fit part {part} at {slot}")
    tail = []
    if doc["robust"] is not None:
        r = doc["robust"]
        tail.append(f"probability clear and settling: {r['probability']:.3f} +- "
                    f"{r['standard_error']:.3f} ({r['samples']} Monte Carlo samples, lower "
                    f"bound {r['lower_bound']:.3f}, target {r['target']:.2f})")
    if doc["forced_response"] is not None:
        f = doc["forced_response"]
        peak = f["peak_in_band"]
        tail.append(f"forced response to {f['excitation']} in the band, peak per N (before -> after): "
                    + ", ".join(f"{k} {peak['before'][k]:.3g} -> {peak['after'][k]:.3g}"
                                for k in peak["before"]))
    return "\n".join([*head, *_across_lines(doc), "", *params, "", *_mode_lines(doc), "",
                      *tail]) + "\n"


def _across_lines(doc: dict[str, Any]) -> list[str]:
    a = doc["across"]
    if a is None:
        return []
    ranges = ", ".join(f"{n} {lo:g}-{hi:g}" for n, (lo, hi) in a["ranges"].items())
    lines = [f"across {ranges}: {a['conditions']} conditions on a grid certified by slope "
             f"bounds ({a['unresolved_intervals']} intervals unresolved); worst condition "
             "per constraint:"]
    for w in a["worst"]:
        slack = "-" if w["slack"] is None else f"{100 * np.expm1(w['slack']):+.1f} %"
        where = ", ".join(f"{k} = {v:.4g}" for k, v in w["condition"].items())
        lines.append(f"  mode {w['mode']} {w['kind']:<9} {slack:>9} at {where}")
    return lines
