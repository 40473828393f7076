"""The design step of a run (the pipeline file's ``[design]``, docs/design.md): supports for
the updated model, as results.json's ``design`` entry and its report.md section."""

from __future__ import annotations

import math
from typing import Any

from hopperid.errors import HopperidError
from hopperid.model import Model
from hopperid.settings import DesignSettings, MarginSettings


def design_document(cfg: DesignSettings | None, margins: MarginSettings, model: Model,
                    update_doc: dict[str, Any] | None) -> dict[str, Any] | None:
    """The ``design`` entry of results.json: ``hopperid design --json`` of ``model`` (the
    updated model when the update converged), or ``{"error": why}``; None without a
    ``[design]`` section (``cfg``). ``margins``: the run's operating band and required
    ratio, the defaults of the design's own."""
    if cfg is None:
        return None
    from hopperid.design import design, read_catalogue, uncertainty_from_results
    from hopperid.design.output import design_json
    from hopperid.design.problem import DEFAULT_MARGIN
    from hopperid.model.conditions import Across

    try:
        uncertainty = None
        if cfg.robust:
            if not update_doc:
                return {"error": "design.robust needs the update's parameter std, and the "
                                 "model was not updated"}
            uncertainty = uncertainty_from_results(update_doc, "update")
        result = design(model, cfg.band_hz or margins.band_hz,
                        margins.required_ratio if cfg.clearance is None else cfg.clearance,
                        cfg.settle_s, cfg.vary, {n: (lo, hi) for n, lo, hi in cfg.bounds},
                        uncertainty, read_catalogue(cfg.catalogue) if cfg.catalogue else None,
                        across=[Across(*a) for a in cfg.across],
                        margin=DEFAULT_MARGIN if cfg.margin is None else cfg.margin)
    except (HopperidError, OSError) as exc:
        return {"error": f"design not run: {exc}"}
    return design_json(result)


def design_markdown(doc: dict[str, Any]) -> list[str]:
    """The report.md section of a results document's ``design`` entry ([] without one)."""
    d = doc.get("design")
    if not d:
        return []
    if "error" in d:
        return ["## Design", "", d["error"]]
    c = d["criteria"]
    lo, hi = c["operating_hz"]
    lines = ["## Design", "",
             f"Operating {lo:g}-{hi:g} Hz, clearance {100 * c['clearance']:g} %"
             + ("" if c["settle_s"] is None else f", settling {c['settle_s']:g} s") + ": "
             + ("**feasible**" if d["feasible"] else "**not feasible**")
             + f"; binding: {d['binding']}.", ""]
    if d["closest_attempt"]:
        lines += [d["closest_attempt"], ""]
    if d.get("across"):
        a = d["across"]
        ranges = ", ".join(f"{n} {lo:g}-{hi:g}" for n, (lo, hi) in a["ranges"].items())
        lines += [f"Designed across {ranges} ({a['conditions']} conditions); the least slack "
                  "per mode: " + "; ".join(
                      f"mode {w['mode']} {w['kind']} {100 * math.expm1(w['slack']):+.1f} % at "
                      + ", ".join(f"{k} = {v:.4g}" for k, v in w["condition"].items())
                      for w in a["worst"] if w["slack"] is not None), ""]
    p = d["proposal"]
    lines += ["| parameter | model | proposal | ratio |", "| --- | --- | --- | --- |"]
    lines += [f"| {n} | {p['initial'][n]:.5g} | {v:.5g} | {p['ratio'][n]:.3f} |"
              for n, v in p["parameters"].items()]
    lines += [f"- fit part **{part}** at {slot}" for slot, part in p.get("parts", {}).items()]
    if d.get("robust"):
        r = d["robust"]
        lines += ["", f"Probability clear and settling: {r['probability']:.3f} +- "
                      f"{r['standard_error']:.3f} ({r['samples']} Monte Carlo samples)."]
    return lines
