"""``hopperid update --from-modes RESULTS.json``: the model fitted to identified modes.

The modes are those of an identification's JSON document (``hopperid identify ... --json``,
output-only or not): each mode's frequency and damping with their standard deviations and
its shape on the model coordinates. :func:`hopperid.updating.modal_fit.fit_modes` fits the
free parameters to them (frequencies, damping ratios, ``1 - MAC``) and says what it cannot
determine: the mass scale, always.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.errors import UpdateError
from hopperid.formatting import format_uncertain, format_value, json_text, parameter_unit
from hopperid.model import Model, assemble, modal_analysis, set_parameters, write_model
from hopperid.updating.free import free_parameters
from hopperid.updating.modal_fit import ModalFit, ModalTargets, fit_modes


def targets_from_document(doc: dict, coordinates: tuple[str, ...], where: str) -> ModalTargets:
    """The modes of an identification document with a shape and a frequency std.

    Raises
    ------
    UpdateError
        The document holds no such mode (naming ``where``).
    """
    modes = [m for m in doc.get("modes", ()) if m.get("shape") and m.get("frequency_std_hz")]
    if not modes:
        raise UpdateError(f"{where}: no identified mode with a shape and a frequency std "
                          "(write it with hopperid identify ... --json)")
    def num(v):
        return float("nan") if v is None else float(v)

    shapes = np.array([[num(m["shape"].get(c)) for m in modes] for c in coordinates])
    return ModalTargets(np.array([m["frequency_hz"] for m in modes], float),
                        np.array([m["frequency_std_hz"] for m in modes], float),
                        np.array([m["damping_ratio"] for m in modes], float),
                        np.array([num(m.get("damping_ratio_std")) for m in modes]), shapes)


def fit_document(path: str | Path, model: Model, free: list[str]) -> ModalFit:
    """Read ``path`` (an identification's JSON) and fit ``free`` of ``model`` to its modes."""
    from hopperid.model import assemble, modal_analysis

    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    coords = modal_analysis(assemble(model)).coordinates
    return fit_modes(model, free_parameters(model, free),
                     targets_from_document(doc, tuple(coords), str(path)))


def fit_json(fit: ModalFit) -> dict:
    """The ``hopperid update --from-modes --json`` document."""
    def plain(v):
        return float(v) if np.isfinite(v) else None

    return {"method": "modal fit (frequencies, damping, MAC)", "converged": fit.converged,
            "parameters": {n: {"initial": float(a), "value": float(b), "std": plain(s),
                               "determined": bool(d)}
                           for n, a, b, s, d in zip(fit.names, fit.initial, fit.values,
                                                    fit.std, fit.determined)},
            "modes": [{"model_mode": int(k) + 1, "frequency_after_hz": float(f),
                       "damping_after": float(z), "mac_after": float(m)}
                      for k, f, z, m in zip(fit.model_mode, fit.frequency_after_hz,
                                            fit.damping_after, fit.mac_after)],
            "undetermined": list(fit.undetermined), "cost": fit.cost}



def fit_document_modes(document: dict, model: Model, free: Sequence[str]
                       ) -> tuple[ModalFit | None, str]:
    """The modal fit of the parameters ``free`` to a results document's (output-only)
    modes; ``(None, why)`` when it cannot run (the nominal model is kept)."""
    if not free:
        return None, "no free parameters: the model was not updated"
    coordinates = tuple(modal_analysis(assemble(model)).coordinates)
    try:
        targets = targets_from_document(document, coordinates, "the output-only modes")
        return fit_modes(model, free_parameters(model, list(free)), targets), ""
    except UpdateError as exc:
        return None, f"model not updated: {exc}"
    except KeyError as exc:
        return None, f"model not updated: update.free: {exc}"

def run_from_modes(args: argparse.Namespace, model: Model, model_path: str) -> int:
    """Fit, write the updated model, print the table (or the JSON document)."""
    try:
        fit = fit_document(args.from_modes, model, args.free.split(","))
    except KeyError as exc:
        raise UpdateError(f"{model_path}: --free: {exc}") from None
    tmp = Path(args.out).with_name(f".{Path(args.out).name}.{os.getpid()}.tmp")
    write_model(set_parameters(model, dict(zip(fit.names, map(float, fit.values)))), tmp)
    os.replace(tmp, args.out)
    if args.json:
        print(json_text(fit_json(fit)))
        return 0 if fit.converged else 1
    print(f"{'parameter':<18} {'unit':<6} {'initial':>10} {'updated ± std':>22}")
    for n, a, b, s, d in zip(fit.names, fit.initial, fit.values, fit.std, fit.determined):
        value = format_uncertain(b, s) if d else f"{format_value(b)} (undetermined)"
        print(f"{n:<18} {parameter_unit(n):<6} {format_value(a):>10} {value:>22}")
    for k, f, m in zip(fit.model_mode, fit.frequency_after_hz, fit.mac_after):
        print(f"model mode {k + 1}: {f:.3f} Hz, MAC {m:.3f}")
    for line in fit.undetermined:
        print(f"not determined: {line}")
    print(f"\nwrote {args.out}", file=sys.stdout)
    return 0 if fit.converged else 1
