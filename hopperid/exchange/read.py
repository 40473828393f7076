"""Read universal files (UFF, ASCII and binary) through pyuff into plain, SI data.

:func:`read_uff` reads every dataset of a file: functions (58, 58b) with their nodes,
directions and SI units; node geometry (15, 2411), trace lines (82), mode shapes (55);
the unit system (164) and the header (151). Datasets that only describe display or mesh
(18 coordinate systems, 2412 elements, 2420 coordinate systems) are skipped and counted;
datasets of any other type (e.g. 1858, the FRF qualifiers Simcenter Testlab writes, or
2414 analysis data) are skipped too, counted, and named in a warning; a function type or
unit not taken is an error naming the file and the dataset's index (0-based, in file
order). :mod:`hopperid.exchange.functions` assembles the functions
into FRF matrices and time histories.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hopperid.errors import LogFormatError
from hopperid.exchange.units import UnitSystem, function_unit, unit_system
from hopperid.model.poles import pole_damping_ratio, pole_frequency_hz

#: Function type of record 6 -> the kind read (others are refused).
FUNCTION_KINDS = {1: "time", 2: "auto_spectrum", 3: "cross_spectrum", 4: "frf",
                  6: "coherence", 9: "psd"}
#: Datasets read; skipped ones are counted in :attr:`UffFile.skipped`.
READ_TYPES = (58, 55, 15, 2411, 82, 164, 151)
SKIPPED_TYPES = (18, 2412, 2420)
#: A dataset's opening and closing line: -1 in I6 (every front end's files end so).
DELIMITER = b"    -1"
_DIRECTIONS = {0: "", 1: "+X", -1: "-X", 2: "+Y", -2: "-Y", 3: "+Z", -3: "-Z",
               4: "+RX", -4: "-RX", 5: "+RY", -5: "-RY", 6: "+RZ", -6: "-RZ"}


@dataclass(frozen=True, order=True)
class Dof:
    """A measurement degree of freedom: node number and signed direction code.

    ``direction``: 0 scalar, 1/2/3 +X/+Y/+Z translation, 4/5/6 rotations; negative:
    along the opposite axis (record 6 of dataset 58).
    """

    node: int
    direction: int

    @property
    def label(self) -> str:
        """``"12+Z"``."""
        return f"{self.node}{_DIRECTIONS.get(self.direction, f'dir{self.direction}')}"


@dataclass(frozen=True, eq=False)
class UffFunction:
    """One dataset 58: a function at a response DOF (and a reference DOF).

    Attributes
    ----------
    index : int
        The dataset's index in its file (0-based).
    kind : str
        One of :data:`FUNCTION_KINDS`' values.
    response, reference : Dof
        ``reference`` is ``Dof(0, 0)`` when the file gives none.
    abscissa : ndarray, shape (n,)
        Time [s] or frequency [Hz], as stored (even or uneven).
    values : ndarray, shape (n,)
        Ordinate in SI (real or complex).
    unit : str
        The SI unit of ``values`` ("m/(N s^2)", "m/s^2", ...).
    dimension : tuple of int
        Exponents of (length, force, time) of ``unit``.
    unit_source : str
        Where the file's unit came from (its label, or dataset 164, or "assumed SI").
    source : str
        The file's path.
    description : str
        ID line 1.
    """

    index: int
    kind: str
    response: Dof
    reference: Dof
    abscissa: np.ndarray
    values: np.ndarray
    unit: str
    dimension: tuple[int, int, int]
    unit_source: str
    source: str
    description: str = ""


@dataclass(frozen=True, eq=False)
class UffMode:
    """One dataset 55 (normal or complex mode) at nodes.

    Attributes
    ----------
    index : int
    frequency_hz : float
        Undamped natural frequency [Hz] (``|lambda| / 2 pi`` for a complex mode).
    damping_ratio : float
        [-] (viscous damping of record 8, or ``-Re lambda / |lambda|``).
    node_nums : ndarray of int, shape (n_nodes,)
    shape : ndarray, shape (n_nodes, n_per_node)
        Values per node (3 translations, or 6 with rotations), complex.
    description : str
    """

    index: int
    frequency_hz: float
    damping_ratio: float
    node_nums: np.ndarray
    shape: np.ndarray
    description: str = ""


@dataclass(frozen=True, eq=False)
class UffFile:
    """Everything read from one universal file.

    Attributes
    ----------
    path : str
    functions : tuple of UffFunction
    node_nums : ndarray of int, shape (n_nodes,)
    node_xyz_m : ndarray, shape (n_nodes, 3)
        Node coordinates [m] (in each node's definition coordinate system).
    trace_lines : tuple of (str, ndarray of int)
        Name and node numbers of each line (0 lifts the pen).
    modes : tuple of UffMode
    units : UnitSystem
    header : dict
        Dataset 151 as pyuff reads it (empty when absent).
    skipped : dict of int to int
        Dataset type -> how many were skipped (display-only datasets and types hopperid
        does not use).
    notes : tuple of str
        What was skipped that hopperid does not use (also warned when read).
    """

    path: str
    functions: tuple[UffFunction, ...]
    node_nums: np.ndarray
    node_xyz_m: np.ndarray
    trace_lines: tuple[tuple[str, np.ndarray], ...]
    modes: tuple[UffMode, ...]
    units: UnitSystem
    header: dict = field(default_factory=dict)
    skipped: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()


def _open(path: Path):
    import pyuff

    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)
            uff = pyuff.UFF(str(path))
            types = [int(t) for t in uff.get_set_types()]
    except Exception as exc:  # pyuff raises bare Exceptions  # noqa: BLE001
        raise LogFormatError(f"{path}: not a universal file: {exc}") from None
    if not types:
        raise LogFormatError(f"{path}: no universal-file dataset found")
    _check_ends_whole(path, len(types))
    return uff, types


def _check_ends_whole(path: Path, n_complete: int) -> None:
    """Raise :class:`LogFormatError` when the file does not end with a dataset's closing
    ``-1`` line: cut short inside a dataset (the reader would drop it unsaid)."""
    size = path.stat().st_size
    with open(path, "rb") as fh:
        fh.seek(max(0, size - 256))
        tail = fh.read()
    tail = tail.rstrip()
    # the I6 delimiter, a line of its own or right after a binary dataset's bytes; a value
    # line cut after its "-1" (as "  -1" of "  -1.83e-02") is not one
    if not tail.endswith(DELIMITER):
        raise LogFormatError(
            f"{path}: the file ends inside a dataset (no closing -1 line at its end, byte "
            f"{size}): cut short? {n_complete} complete dataset(s) before it")


def _read_set(uff, path: Path, index: int, kind: int) -> dict:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")        # pyuff warns on odd but readable headers
            return uff.read_sets(index)             # and leaves its files to the GC
    except Exception as exc:  # noqa: BLE001
        raise LogFormatError(f"{path}: dataset {index} (type {kind}): cannot be read: "
                             f"{exc}") from None


def read_uff(path: str | Path) -> UffFile:
    """Read a universal file (ASCII or binary datasets, any mix).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    UffFile

    Raises
    ------
    LogFormatError
        Not a universal file; a function type or unit not taken; a dataset that holds
        fewer values than its header announces. The message names the file and the
        dataset's index.
    FileNotFoundError

    Warns
    -----
    UserWarning
        Datasets of types hopperid does not use were skipped (their types and indices).
    """
    path = Path(path)
    uff, types = _open(path)
    unused = [(i, t) for i, t in enumerate(types) if t not in READ_TYPES + SKIPPED_TYPES]
    notes = ()
    if unused:
        listed = ", ".join(f"{i} (type {t})" for i, t in unused[:8]) + \
            (f" and {len(unused) - 8} more" if len(unused) > 8 else "")
        notes = (f"{path}: skipped {len(unused)} dataset(s) of types hopperid does not use: "
                 f"{listed} (hopperid reads datasets {', '.join(map(str, READ_TYPES))})",)
        warnings.warn(notes[0], stacklevel=2)
    sets = {i: _read_set(uff, path, i, t) for i, t in enumerate(types) if t in READ_TYPES}
    system = next((unit_system(d) for d in sets.values() if d.get("type") == 164), UnitSystem())
    functions = tuple(_function(d, i, path, system) for i, d in sets.items()
                      if d.get("type") == 58)
    nums, xyz = _nodes([d for d in sets.values() if d.get("type") in (15, 2411)], system)
    traces = tuple((str(d.get("id", "")).strip(), np.asarray(d["nodes"], dtype=int))
                   for d in sets.values() if d.get("type") == 82)
    modes = tuple(_mode(d, i, path, system) for i, d in sets.items() if d.get("type") == 55)
    skipped: dict[int, int] = {}
    for t in types:
        if t not in READ_TYPES:
            skipped[t] = skipped.get(t, 0) + 1
    header = next((d for d in sets.values() if d.get("type") == 151), {})
    return UffFile(str(path), functions, nums, xyz, traces, modes, system, header, skipped,
                   notes)


def _function(d: dict, index: int, path: Path, system: UnitSystem) -> UffFunction:
    where = f"{path}: dataset {index} (58)"
    ftype = int(d.get("func_type", 0))
    if ftype not in FUNCTION_KINDS:
        raise LogFormatError(f"{where}: function type {ftype} not taken (hopperid reads "
                             + ", ".join(f"{k} {v}" for k, v in FUNCTION_KINDS.items()) + ")")
    values = np.asarray(d.get("data", ()))
    x = np.asarray(d.get("x", ()), dtype=float)
    announced = int(d.get("num_pts", values.size))
    if values.size != announced or x.size != values.size:
        raise LogFormatError(f"{where}: the header announces {announced} points, the dataset "
                             f"holds {values.size} (a damaged or truncated file)")
    if values.size < 2 or not np.all(np.diff(x) > 0):
        raise LogFormatError(f"{where}: the abscissa must hold >= 2 strictly increasing values")
    _check_values(values, where)
    unit, unit_source = function_unit(d, where, system)
    x_unit = _abscissa_factor(d, where, FUNCTION_KINDS[ftype])
    if FUNCTION_KINDS[ftype] == "coherence":
        unit, unit_source = unit.__class__(1.0, (0, 0, 0)), "coherence (dimensionless)"
    return UffFunction(index, FUNCTION_KINDS[ftype],
                       Dof(int(d.get("rsp_node", 0)), int(d.get("rsp_dir", 0))),
                       Dof(int(d.get("ref_node", 0)), int(d.get("ref_dir", 0))),
                       x * x_unit, values * unit.factor, unit.si_name, unit.dimension,
                       unit_source, str(path), str(d.get("id1", "")).strip())


#: Largest ratio of a function's largest magnitude to its median one (240 dB): beyond it a
#: value is no measurement (a corrupted number; it overflows the modal fit).
MAX_DYNAMIC_RANGE = 1e12


def _check_values(values: np.ndarray, where: str) -> None:
    """Raise :class:`LogFormatError` on a non-finite value, a function of zeros only (a dead
    or unconnected channel) or a value beyond ``MAX_DYNAMIC_RANGE`` x the median."""
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise LogFormatError(f"{where}: non-finite value at point {bad}")
    size = np.abs(values)
    if not np.any(size > 0):
        raise LogFormatError(f"{where}: every value is zero (a dead or unconnected channel?)")
    typical = np.median(size[size > 0])
    if size.max() > MAX_DYNAMIC_RANGE * typical or size.max() > 1e150:
        bad = int(np.argmax(size))
        raise LogFormatError(f"{where}: value {values[bad]:.3g} at point {bad} lies more than "
                             f"{MAX_DYNAMIC_RANGE:.0e} x above the median magnitude "
                             f"{typical:.3g}: a corrupted number?")


def _abscissa_factor(d: dict, where: str, kind: str) -> float:
    """Factor of the abscissa to s (time) or Hz (the others); checks its data type."""
    code = int(d.get("abscissa_spec_data_type", 0) or 0)
    label = str(d.get("abscissa_axis_units_lab", "") or "").strip().lower()
    want = 17 if kind == "time" else 18
    if code not in (0, 1, want):
        raise LogFormatError(f"{where}: abscissa data type {code} does not fit a {kind} "
                             f"function (expected {want}: {'time' if want == 17 else 'frequency'})")
    scale = {"ms": 1e-3, "khz": 1e3, "rad/s": 1 / (2 * np.pi)}
    return scale.get(label, 1.0)


def _nodes(sets: list[dict], system: UnitSystem) -> tuple[np.ndarray, np.ndarray]:
    if not sets:
        return np.zeros(0, dtype=int), np.zeros((0, 3))
    nums = np.concatenate([np.asarray(d["node_nums"], dtype=float).astype(int) for d in sets])
    xyz = np.concatenate([np.column_stack([np.asarray(d[k], dtype=float) for k in "xyz"])
                          for d in sets])
    return nums, xyz / system.length


def _mode(d: dict, index: int, path: Path, system: UnitSystem) -> UffMode:
    where = f"{path}: dataset {index} (55)"
    analysis = int(d.get("analysis_type", 0))
    if analysis == 2:
        f_hz, zeta = float(d["freq"]), float(d.get("modal_damp_vis", 0.0))
    elif analysis in (3, 7):
        lam = complex(d["eig"])
        f_hz, zeta = float(pole_frequency_hz(lam)), float(pole_damping_ratio(lam))
    else:
        raise LogFormatError(f"{where}: analysis type {analysis} not taken (2 normal mode, "
                             "3/7 complex eigenvalue)")
    n_per = int(d.get("n_data_per_node", 3))
    cols = [np.asarray(d[f"r{k}"]) for k in range(1, n_per + 1) if f"r{k}" in d]
    shape = np.column_stack(cols).astype(complex)
    if n_per in (3, 6):                       # translations in the file's length unit
        shape[:, :3] /= system.length
    return UffMode(index, f_hz, zeta, np.asarray(d["node_nums"], dtype=float).astype(int),
                   shape, str(d.get("id1", "")).strip())
