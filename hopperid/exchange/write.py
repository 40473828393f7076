"""Write universal files through pyuff: FRFs (58/58b), modes (55), nodes (15), trace lines (82).

The builders return pyuff dataset dictionaries (plain data); :func:`write_uff` writes a
list of them atomically. Everything is written in SI with a dataset 164 saying so, unit
labels on every axis, double precision.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.exchange.read import Dof

#: (length, force, time) exponents of an FRF -> (numerator data type, label).
_NUMERATORS = {(1, -1, -2): (12, "m/s^2"), (1, -1, -1): (11, "m/s"), (1, -1, 0): (8, "m")}


def units_dataset() -> dict:
    """Dataset 164: SI (metre, newton, second)."""
    return {"type": 164, "units_code": 1, "units_description": "SI - mks (m, N, s)",
            "temp_mode": 2, "length": 1.0, "force": 1.0, "temp": 1.0, "temp_offset": 273.15}


def header_dataset(model_name: str, description: str) -> dict:
    """Dataset 151: the model name and what wrote the file."""
    return {"type": 151, "model_name": model_name[:80] or "NONE",
            "description": description[:80] or "NONE", "db_app": "hopperid",
            "program": "hopperid", "date_db_created": "NONE", "time_db_created": "NONE",
            "version_db1": 0, "version_db2": 0, "file_type": 0, "date_db_saved": "NONE",
            "time_db_saved": "NONE", "date_db_written": "NONE", "time_db_written": "NONE"}


def _dataset58(func_type: int, rsp: Dof, ref: Dof, x: np.ndarray, data: np.ndarray, *,
               id1: str, binary: bool, ord_data_type: int, abscissa: tuple[int, str, str],
               ordinate: tuple[int, str, str], denominator: tuple[int, str, str]) -> dict:
    """One pyuff dataset 58: ``abscissa``, ``ordinate`` and ``denominator`` are (specific
    data type, units label, axis label); the abscissa is written even when it is."""
    dx = np.diff(x)
    even = bool(x.size > 1 and np.allclose(dx, dx[0], rtol=1e-9, atol=0))
    out = {"type": 58, "binary": int(binary), "id1": id1[:80], "id2": "NONE", "id3": "NONE",
           "id4": "NONE", "id5": "NONE", "func_type": func_type, "func_id": 0, "ver_num": 0,
           "load_case_id": 0, "rsp_ent_name": "NONE", "rsp_node": rsp.node,
           "rsp_dir": rsp.direction, "ref_ent_name": "NONE", "ref_node": ref.node,
           "ref_dir": ref.direction, "ord_data_type": ord_data_type, "num_pts": x.size,
           "abscissa_spacing": int(even), "abscissa_min": float(x[0]) if even else 0.0,
           "abscissa_inc": float(dx[0]) if even else 0.0, "z_axis_value": 0.0,
           "data": data, "x": x}
    for prefix, (code, units, label) in (("abscissa", abscissa), ("ordinate", ordinate),
                                         ("orddenom", denominator),
                                         ("z_axis", (0, "NONE", "NONE"))):
        out.update({f"{prefix}_spec_data_type": code, f"{prefix}_axis_units_lab": units,
                    f"{prefix}_len_unit_exp": 0, f"{prefix}_force_unit_exp": 0,
                    f"{prefix}_temp_unit_exp": 0, f"{prefix}_axis_lab": label})
    return out


def frf_datasets(frequency_hz: np.ndarray, H: np.ndarray, responses: Sequence[Dof],
                 references: Sequence[Dof], *, dimension: tuple[int, int, int] = (1, -1, -2),
                 description: str = "FRF", binary: bool = True) -> list[dict]:
    """Datasets 58 (58b when ``binary``) of ``H[response, reference, f]`` [SI].

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_f,)
        [Hz]; written evenly spaced when it is, else with its abscissa values.
    H : ndarray, shape (n_resp, n_ref, n_f), complex
    responses, references : sequence of Dof
    dimension : (int, int, int)
        (length, force, time) exponents of H: accelerance (1, -1, -2) by default.
    description : str
        ID line 1 (the response/reference labels are appended).
    binary : bool
    """
    f = np.asarray(frequency_hz, dtype=float)
    code, label = _NUMERATORS.get(tuple(dimension), (1, "NONE"))
    return [_dataset58(4, rsp, ref, f, np.asarray(H[o, i], dtype=complex),
                       id1=f"{description} {rsp.label}/{ref.label}", binary=binary,
                       ord_data_type=6, abscissa=(18, "Hz", "Frequency"),
                       ordinate=(code, label, "Response"), denominator=(13, "N", "Force"))
            for o, rsp in enumerate(responses) for i, ref in enumerate(references)]


def time_datasets(time_s: np.ndarray, values: np.ndarray, responses: Sequence[Dof], *,
                  description: str = "response", binary: bool = True) -> list[dict]:
    """Datasets 58 (58b when ``binary``) of time responses, function type 1, in m/s^2.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Evenly spaced sample times [s].
    values : ndarray, shape (n_channels, n)
        Accelerations [m/s^2].
    responses : sequence of Dof
        The channel of each row (node and direction).
    description : str
        ID line 1 (the channel's label is appended).
    binary : bool
    """
    t = np.asarray(time_s, dtype=float)
    dt = np.diff(t)
    if t.size < 2 or not np.allclose(dt, dt[0], rtol=1e-9, atol=0):
        raise ValueError("time_datasets: time_s must be evenly spaced with >= 2 samples")
    return [_dataset58(1, rsp, Dof(0, 0), t, row, id1=f"{description} {rsp.label}",
                       binary=binary, ord_data_type=4, abscissa=(17, "s", "Time"),
                       ordinate=(12, "m/s^2", "Acceleration"),
                       denominator=(0, "NONE", "NONE"))
            for row, rsp in zip(np.asarray(values, dtype=float), responses)]


def mode_datasets(frequency_hz: Sequence[float], damping_ratio: Sequence[float],
                  node_nums: Sequence[int], shapes: np.ndarray, description: str = "mode"
                  ) -> list[dict]:
    """Datasets 55 (normal mode, analysis type 2) of shapes at nodes.

    Parameters
    ----------
    frequency_hz, damping_ratio : sequence of float
        Undamped natural frequency [Hz] and viscous damping ratio [-] of each mode.
    node_nums : sequence of int
    shapes : ndarray, shape (n_nodes, 3, n_modes)
        Real displacement per node along x, y, z (the real part is written).
    description : str
        ID line 1 ("<description> <k>").
    """
    shapes = np.real(np.asarray(shapes))
    nodes = np.asarray(node_nums, dtype=float)
    out = []
    for k, (f, z) in enumerate(zip(frequency_hz, damping_ratio)):
        out.append({
            "type": 55, "id1": f"{description} {k + 1}"[:80], "id2": "NONE", "id3": "NONE",
            "id4": "NONE", "id5": "NONE", "model_type": 1, "analysis_type": 2,
            "data_ch": 2, "spec_data_type": 8, "data_type": 2, "n_data_per_node": 3,
            "load_case": 1, "mode_n": k + 1, "freq": float(f), "modal_m": 1.0,
            "modal_damp_vis": float(z), "modal_damp_his": 0.0, "node_nums": nodes,
            "r1": shapes[:, 0, k].copy(), "r2": shapes[:, 1, k].copy(),
            "r3": shapes[:, 2, k].copy()})
    return out


def nodes_dataset(node_nums: Sequence[int], xyz_m: np.ndarray) -> dict:
    """Dataset 15: node coordinates [m] in the global frame."""
    xyz = np.asarray(xyz_m, dtype=float).reshape(-1, 3)
    n = xyz.shape[0]
    return {"type": 15, "node_nums": np.asarray(node_nums, dtype=float),
            "def_cs": np.zeros(n), "disp_cs": np.zeros(n), "color": np.full(n, 8.0),
            "x": xyz[:, 0].copy(), "y": xyz[:, 1].copy(), "z": xyz[:, 2].copy()}


def trace_dataset(number: int, name: str, nodes: Sequence[int]) -> dict:
    """Dataset 82: a trace line through ``nodes`` (0 lifts the pen)."""
    nodes = np.asarray(nodes, dtype=float)
    return {"type": 82, "trace_num": int(number), "n_nodes": int(nodes.size), "color": 8,
            "id": name[:80] or "NONE", "nodes": nodes}


def write_uff(path: str | Path, datasets: Sequence[dict]) -> Path:
    """Write ``datasets`` to ``path`` atomically (a temporary file, then renamed).

    pyuff's "overwrite" mode drops the first binary dataset, so every dataset is added
    to a fresh temporary file. pyuff re-reads and re-indexes the file after each dataset
    (quadratic in their number; most of the time for a results file of 128 datasets),
    which writing does not need: that refresh is skipped. The file pyuff opens and leaves
    open (the text handle it reopens after a 58b dataset's doubles) is closed by reference
    count when its function returns, in no cycle: no garbage collection is needed before
    the rename (a full one took 0.15 s in the test session's heap).
    """
    import pyuff

    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.unlink(missing_ok=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)   # pyuff leaves a file to be closed
            uff = pyuff.UFF(str(tmp))
            uff.refresh = lambda: True    # pyuff re-reads the whole file after each set
            uff.write_sets([dict(d) for d in datasets], mode="add")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
