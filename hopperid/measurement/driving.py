"""The driving-point channel of an excitation: on the body it pushes, the sensor nearest
the point it pushes at, along the force (kinematics of the setup on the model)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hopperid.ingest import TestSetup
from hopperid.model import Model, build_chain


def driving_channels(info: dict[str, Any], setup: TestSetup | None, model: Model | None
                     ) -> list[int]:
    """Indices of the driving-point channel of each input of an FRF: on the excited body,
    the sensor nearest the excitation point (for a coordinate excitation, the first body
    the coordinate moves), its axis along the force or, failing that, of largest response.

    Parameters
    ----------
    info : dict
        An FRF's entry of the results document: ``inputs`` (excitation names) and
        ``channels`` (``"<sensor>.<axis>"``, in the FRF's output order).
    setup, model
        The test's setup and model; None (either): no driving point is known, ``[]``.
    """
    if setup is None or model is None:
        return []
    chain = build_chain(model)
    channels = list(info.get("channels", []))
    out = []
    for name in info.get("inputs", []):
        exc = next((e for e in setup.excitations if e.name == name), None)
        if exc is None:
            continue
        if exc.body:
            body, point = exc.body, np.asarray(exc.point_m, float)
        elif exc.dof in chain.coordinates:
            k = chain.coordinates.index(exc.dof)
            moving = [b for b in range(len(chain.body_names)) if np.any(chain.d1[b, k])]
            if not moving:
                continue
            body = chain.body_names[moving[0]]
            point = np.asarray(model.bodies[moving[0]].mass_centre_m, float)
        else:
            continue
        sensors = [s for s in setup.sensors if s.body == body]
        if not sensors:
            continue
        near = min(sensors, key=lambda s: np.linalg.norm(np.asarray(s.position_m) - point))
        axis = _axis(exc, chain)
        pick = [c for c, ch in enumerate(channels) if ch == f"{near.name}.{axis}"]
        out += [c for c in pick if c not in out]
    return out


def _axis(exc: Any, chain: Any) -> str:
    """The axis (x, y or z) an excitation pushes along: its dof's letter or its first field."""
    if exc.dof:
        return exc.dof[0] if exc.dof[0] in "xyz" else "x"
    return exc.fields[0].rsplit(".", 1)[-1] if exc.fields else "x"
