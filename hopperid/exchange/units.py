"""Units of universal-file functions and their conversion to SI.

A dataset 58 states *what* its ordinate is (the specific data type of record 9 and, for
FRFs, of the denominator in record 10: 8 displacement, 11 velocity, 12 acceleration, 13
excitation force, ...) and usually *in what unit* (the axis-units labels, such as ``g``,
``mm/s``, ``(m/s^2)/N``, ``in/lbf``). The unit label wins when present; otherwise the unit
factors of dataset 164 (``SI value = file value / factor**exponent``) apply to the data
type's dimension; with neither, the file is taken to be in SI (and that is recorded).

Every unit is reduced to a factor to SI and the exponents of (length, force, time); a
label that cannot be parsed, or whose dimension does not fit the data type, is an error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hopperid.errors import LogFormatError

STANDARD_GRAVITY_M_S2 = 9.80665
#: unit atom -> (factor to SI, (length, force, time) exponents). Mass is force s^2 / length.
ATOMS: dict[str, tuple[float, tuple[int, int, int]]] = {
    "m": (1.0, (1, 0, 0)), "mm": (1e-3, (1, 0, 0)), "cm": (1e-2, (1, 0, 0)),
    "um": (1e-6, (1, 0, 0)), "µm": (1e-6, (1, 0, 0)), "μm": (1e-6, (1, 0, 0)),
    "in": (0.0254, (1, 0, 0)), "inch": (0.0254, (1, 0, 0)), "ft": (0.3048, (1, 0, 0)),
    "mil": (2.54e-5, (1, 0, 0)),
    "s": (1.0, (0, 0, 1)), "sec": (1.0, (0, 0, 1)), "ms": (1e-3, (0, 0, 1)),
    "hz": (1.0, (0, 0, -1)), "rpm": (1 / 60, (0, 0, -1)),
    "n": (1.0, (0, 1, 0)), "kn": (1e3, (0, 1, 0)), "mn": (1e-3, (0, 1, 0)),
    "lbf": (4.4482216152605, (0, 1, 0)), "lb": (4.4482216152605, (0, 1, 0)),
    "kgf": (STANDARD_GRAVITY_M_S2, (0, 1, 0)),
    "g": (STANDARD_GRAVITY_M_S2, (1, 0, -2)), "gn": (STANDARD_GRAVITY_M_S2, (1, 0, -2)),
    "kg": (1.0, (-1, 1, 2)),
    "pa": (1.0, (-2, 1, 0)), "kpa": (1e3, (-2, 1, 0)), "psi": (6894.757293168, (-2, 1, 0)),
    "1": (1.0, (0, 0, 0)), "-": (1.0, (0, 0, 0)),
}
#: Specific data type of records 8-11 -> (name, (length, force, time) exponents).
DATA_TYPES: dict[int, tuple[str, tuple[int, int, int] | None]] = {
    0: ("unknown", None), 1: ("general", None), 8: ("displacement", (1, 0, 0)),
    9: ("reaction force", (0, 1, 0)), 11: ("velocity", (1, 0, -1)),
    12: ("acceleration", (1, 0, -2)), 13: ("excitation force", (0, 1, 0)),
    15: ("pressure", (-2, 1, 0)), 16: ("mass", (-1, 1, 2)), 17: ("time", (0, 0, 1)),
    18: ("frequency", (0, 0, -1)),
}
_SI_NAMES = {(1, 0, 0): "m", (1, 0, -1): "m/s", (1, 0, -2): "m/s^2", (0, 1, 0): "N",
             (0, 0, 1): "s", (0, 0, -1): "Hz", (-2, 1, 0): "Pa", (0, 0, 0): "1",
             (-1, 1, 2): "kg", (1, -1, 0): "m/N", (1, -1, -1): "m/(N s)",
             (1, -1, -2): "m/(N s^2)", (-1, 1, 0): "N/m", (-1, 1, 1): "N s/m"}
_NONE_LABELS = {"", "none", "unknown", "n/a"}
_TOKEN = re.compile(r"\s*(\(|\)|/|\*|\.|·|[A-Za-zµμ]+|-?\d+|-)\s*")


@dataclass(frozen=True)
class Unit:
    """A unit as a factor to SI and its (length, force, time) exponents.

    ``value_SI = factor * value``.
    """

    factor: float
    dimension: tuple[int, int, int]

    def __mul__(self, other: Unit) -> Unit:
        return Unit(self.factor * other.factor,
                    tuple(a + b for a, b in zip(self.dimension, other.dimension)))

    def __pow__(self, n: int) -> Unit:
        return Unit(self.factor ** n, tuple(n * a for a in self.dimension))

    @property
    def si_name(self) -> str:
        """The SI unit's name ("m/s^2", "m/(N s^2)", ...; exponents if it has no name)."""
        parts = [f"{name}^{e}" if e != 1 else name
                 for name, e in zip(("m", "N", "s"), self.dimension) if e]
        return _SI_NAMES.get(self.dimension, " ".join(parts))


def _normalise(label: str) -> str:
    text = label.strip().replace("²", "^2").replace("³", "^3").replace("\ufffd", "^2")
    text = re.sub(r"\^\s*", "", text)           # m/s^2 -> m/s2
    return re.sub(r"([A-Za-zµμ])(-?\d)", r"\1 \2", text)   # s2 -> "s 2" (atom, exponent)


def _parse_product(tokens: list[str], pos: int) -> tuple[Unit, int]:
    """Parse ``term ((*|/) term)*`` from ``tokens[pos]``; a term is an atom or (...)."""
    unit, sign = Unit(1.0, (0, 0, 0)), 1
    while pos < len(tokens) and tokens[pos] != ")":
        tok = tokens[pos]
        if tok in ("*", ".", "·"):
            sign, pos = 1, pos + 1
            continue
        if tok == "/":
            sign, pos = -1, pos + 1
            continue
        if tok == "(":
            term, pos = _parse_product(tokens, pos + 1)
            if pos >= len(tokens):
                raise ValueError("unbalanced parenthesis")
            pos += 1
        elif tok.lower() in ATOMS or tok in ATOMS:
            factor, dim = ATOMS.get(tok, ATOMS.get(tok.lower()))
            term, pos = Unit(factor, dim), pos + 1
        else:
            raise ValueError(f"unknown unit {tok!r}")
        if pos < len(tokens) and re.fullmatch(r"-?\d+", tokens[pos]):
            term, pos = term ** int(tokens[pos]), pos + 1
        unit, sign = unit * term ** sign, 1       # "N s/m": a space multiplies
    return unit, pos


def parse_unit(label: str) -> Unit | None:
    """The :class:`Unit` of a label such as ``"g/N"``, ``"(m/s^2)/N"``, ``"in/lbf"``.

    Returns None for an absent label ("", "NONE"). Raises ``ValueError`` naming the
    part it cannot read.
    """
    if label.strip().lower() in _NONE_LABELS:
        return None
    text = _normalise(label)
    tokens = [t for t in _TOKEN.findall(text)]
    if "".join(tokens).replace(" ", "") != text.replace(" ", ""):
        raise ValueError(f"cannot read unit {label!r}")
    unit, pos = _parse_product(tokens, 0)
    if pos != len(tokens):
        raise ValueError(f"unbalanced parenthesis in {label!r}")
    return unit


@dataclass(frozen=True)
class UnitSystem:
    """Dataset 164: ``SI = file value / factor`` for length, force (and time: 1)."""

    length: float = 1.0
    force: float = 1.0
    description: str = "SI (assumed: no dataset 164)"

    def unit(self, dimension: tuple[int, int, int]) -> Unit:
        """The file's unit of a quantity of ``dimension`` as a :class:`Unit`."""
        length, force, _ = dimension
        return Unit(self.length ** -length * self.force ** -force, dimension)


def function_unit(dataset: dict, where: str, system: UnitSystem) -> tuple[Unit, str]:
    """The ordinate unit of a dataset 58 (``numerator / denominator``) and how it was known.

    Parameters
    ----------
    dataset : dict
        As pyuff returns it.
    where : str
        ``"FILE: dataset N"`` for the messages.
    system : UnitSystem
        The file's dataset 164 (or SI).

    Raises
    ------
    LogFormatError
        A unit label that cannot be read, or whose dimension does not fit the data type.
    """
    num = _axis_unit(dataset, "ordinate", where, system)
    if dataset.get("func_type") in (4, 5):            # FRF, transmissibility: num/denominator
        den_type = int(dataset.get("orddenom_spec_data_type", 0) or 0)
        den_label = str(dataset.get("orddenom_axis_units_lab", "") or "")
        if den_type or den_label.strip().lower() not in _NONE_LABELS:
            den = _axis_unit(dataset, "orddenom", where, system)
            unit = num[0] * den[0] ** -1
            return unit, f"{num[1]} / {den[1]}"
    return num


def _axis_unit(dataset: dict, axis: str, where: str, system: UnitSystem) -> tuple[Unit, str]:
    code = int(dataset.get(f"{axis}_spec_data_type", 0) or 0)
    label = str(dataset.get(f"{axis}_axis_units_lab", "") or "")
    name, dimension = DATA_TYPES.get(code, (f"data type {code}", None))
    try:
        unit = parse_unit(label)
    except ValueError as exc:
        raise LogFormatError(f"{where}: {axis} unit: {exc} ({name})") from None
    if unit is not None:
        if dimension is not None and unit.dimension != dimension:
            raise LogFormatError(f"{where}: {axis} unit {label!r} is not a unit of {name}")
        return unit, f"{label.strip()}"
    if dimension is None:
        exps = tuple(int(dataset.get(f"{axis}_{k}_unit_exp", 0) or 0)
                     for k in ("len", "force"))
        dimension = (exps[0], exps[1], 0)
    return system.unit(dimension), f"{name} in {system.description}"


def unit_system(dataset: dict) -> UnitSystem:
    """The :class:`UnitSystem` of a dataset 164 as pyuff returns it."""
    return UnitSystem(float(dataset.get("length", 1.0)), float(dataset.get("force", 1.0)),
                      f"units of dataset 164 ({str(dataset.get('units_description', '')).strip()})")
