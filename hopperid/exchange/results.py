"""``results.uff``: one test's results as a universal file (beside results.json).

Node geometry (15): node ``k`` (1-based) is the setup's k-th sensor at its position, nodes
101-108 the corners of the hopper box (the bounding box of the hopper's sensors and
support points), 201-202 the rod (from the box face to its mass centre), 301.. the
excitations at their points. Trace lines (82) draw the box and the rod. Measured and model
FRFs (58b, accelerance [(m/s^2)/N], response ``node k`` along the hopper axis each sensor
axis points along, reference ``300 + j`` of the j-th excitation; described "measured test
K", "initial model test K" and "updated model test K"), identified and model modes (55,
"identified mode k", and "updated model mode k" or, without an update, "initial model mode
k") as displacements of every node along x, y, z, from the shapes on the model coordinates.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.exchange.read import Dof
from hopperid.exchange.write import (frf_datasets, header_dataset, mode_datasets,
                                     nodes_dataset, trace_dataset, units_dataset, write_uff)
from hopperid.ingest import TestSetup, load_setup
from hopperid.model import build_basis, read_model
from hopperid.model.response import point_outputs, signed_axis

FILE = "results.uff"
BOX_NODES = tuple(range(101, 109))
ROD_NODES = (201, 202)
#: Node of the setup's first excitation; excitation ``j`` (0-based) is node ``301 + j``.
EXCITATION_NODE = 301
#: The hopper box as one trace: bottom loop, top loop, then the four verticals (0 lifts).
BOX_TRACE = (101, 102, 103, 104, 101, 105, 106, 107, 108, 105, 0, 102, 106, 0, 103, 107,
             0, 104, 108)


def geometry(setup: TestSetup, model) -> tuple[list[int], np.ndarray, list[str]]:
    """Node numbers, positions [m] and bodies of the sensors, box corners, rod and forces."""
    bodies = {b.name: b for b in model.bodies}
    nums = list(range(1, len(setup.sensors) + 1))
    xyz = [list(s.position_m) for s in setup.sensors]
    on = [s.body for s in setup.sensors]
    hopper = model.bodies[0].name
    points = [p for p, b in zip(xyz, on) if b == hopper]
    points += [list(e.point_m) for e in model.elements if e.body == hopper]
    lo, hi = np.min(points, axis=0), np.max(points, axis=0)
    for k, (ix, iy, iz) in enumerate(((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                                      (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))):
        nums.append(BOX_NODES[k])
        xyz.append([(lo, hi)[ix][0], (lo, hi)[iy][1], (lo, hi)[iz][2]])
        on.append(hopper)
    rods = [b for b in model.bodies[1:]]
    if rods:
        centre = np.asarray(rods[0].mass_centre_m, dtype=float)
        nums += list(ROD_NODES)
        xyz += [[hi[0], centre[1], centre[2]], list(centre)]
        on += [rods[0].name, rods[0].name]
    for j, exc in enumerate(setup.excitations):
        if exc.point_m and exc.body in bodies:
            nums.append(EXCITATION_NODE + j)
            xyz.append(list(exc.point_m))
            on.append(exc.body)
    return nums, np.asarray(xyz, dtype=float), on


def node_shapes(q_shapes: np.ndarray, chain, xyz: np.ndarray, on: Sequence[str]) -> np.ndarray:
    """Displacement ``[node, axis, mode]`` of each node from shapes ``q[dof, mode]``."""
    q = np.nan_to_num(np.asarray(q_shapes, dtype=float))
    return np.stack([point_outputs(chain, b, p, ("x", "y", "z")) @ q for p, b in zip(xyz, on)])


def response_dofs(channels: Sequence[str], setup: TestSetup) -> list[Dof]:
    """``"s5.x"`` -> ``Dof(5, +3)`` when s5's x axis points along the hopper's z."""
    index = {s.name: k for k, s in enumerate(setup.sensors)}
    out = []
    for ch in channels:
        name, axis = ch.rsplit(".", 1)
        k = index[name]
        sign, hopper_axis = signed_axis(setup.sensors[k].axes["xyz".index(axis)])
        out.append(Dof(k + 1, int(sign) * (hopper_axis + 1)))
    return out


def reference_dofs(inputs: Sequence[str], setup: TestSetup) -> list[Dof]:
    """Excitation ``j`` -> node ``301 + j``, along the axis of its dof or first field."""
    names = [e.name for e in setup.excitations]
    out = []
    for name in inputs:
        j = names.index(name) if name in names else len(names) + inputs.index(name)
        exc = setup.excitations[j] if j < len(names) else None
        axis = (exc.dof[:1] if exc and exc.dof else
                (exc.axes[0] if exc and exc.axes else (exc.fields[0][-1] if exc else "")))
        direction = int(signed_axis(axis)[0]) * ("xyz".index(axis[-1]) + 1) \
            if axis and axis[-1] in "xyz" else 0
        out.append(Dof(EXCITATION_NODE + j, direction))
    return out


def _mode_shapes(modes: Sequence[dict], coordinates: Sequence[str]) -> np.ndarray:
    return np.array([[np.nan if (m.get("shape") or {}).get(c) is None else m["shape"][c]
                      for c in coordinates] for m in modes]).T.reshape(len(coordinates), -1)


def results_datasets(document: dict, arrays: dict[str, np.ndarray], setup: TestSetup, model
                     ) -> list[dict]:
    """The datasets of ``results.uff`` (see the module docstring) from a run's results
    document (results.json) and arrays (arrays.npz)."""
    basis = build_basis(model)
    coords = basis.chain.coordinates
    nums, xyz, on = geometry(setup, model)
    doc = document
    sets = [header_dataset(str(doc.get("pipeline", {}).get("name", "hopperid")),
                           "hopperid results"), units_dataset(), nodes_dataset(nums, xyz),
            trace_dataset(1, "hopper box", [n for n in BOX_TRACE if n == 0 or n in nums])]
    if ROD_NODES[0] in nums:
        sets.append(trace_dataset(2, "rod", ROD_NODES))
    for entry in doc.get("frfs", []):
        key = f"frf.{entry['key']}"
        rsp, ref = response_dofs(entry["channels"], setup), reference_dofs(entry["inputs"], setup)
        for name, label in (("H", "measured"), ("model_initial", "initial model"),
                            ("model_updated", "updated model")):
            if f"{key}.{name}" in arrays:
                sets += frf_datasets(arrays[f"{key}.frequency_hz"],
                                     arrays[f"{key}.{name}"], rsp, ref,
                                     description=f"{label} test {entry['key']}")
    model_modes = doc.get("model_modes") or {}
    which = "updated model mode" if model_modes.get("after") else "initial model mode"
    for modes, label in ((doc.get("modes", []), "identified mode"),
                         (model_modes.get("after") or model_modes.get("before") or [], which)):
        if modes:
            shapes = node_shapes(_mode_shapes(modes, coords), basis.chain, xyz, on)
            sets += mode_datasets([m["frequency_hz"] for m in modes],
                                  [m["damping_ratio"] for m in modes], nums, shapes, label)
    return sets


def write_results_uff(document: dict, arrays: dict[str, np.ndarray], setup_path: str | Path,
                      model_path: str | Path | None, out_dir: str | Path) -> Path:
    """Write ``OUT/results.uff`` from a run's results document and arrays, its setup and
    model files."""
    setup = load_setup(setup_path)
    model = read_model(model_path or setup.model)
    return write_uff(Path(out_dir) / FILE, results_datasets(document, arrays, setup, model))
