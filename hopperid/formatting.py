"""Numbers as people read them: rounded to their uncertainty, with their unit.

One rule for every output (CLI prints, report.md, verdicts): a value with a standard
deviation is rounded to the std's first significant digit (``83996.76 +- 1.5 N/m`` ->
``83 997 ± 2 N/m``); a value without one gets a fixed number of decimals or four
significant digits (``34.00 Hz``). Integer parts of five digits and more are grouped by
thousands with a space.
"""

from __future__ import annotations

import math
from typing import Any

#: Units of model parameters by the last part of their name (``support.c_x`` -> "c").
PARAMETER_UNITS = {"c": "N/m", "b": "N s/m", "m": "kg", "J": "kg m^2"}


def _finite(value: Any) -> bool:
    """A real, finite number (not a bool, not None)."""
    if isinstance(value, bool) or value is None:
        return False
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _group(text: str) -> str:
    """``"83997.5"`` -> ``"83 997.5"`` (integer parts of 5+ digits only)."""
    sign, body = ("-", text[1:]) if text.startswith("-") else ("", text)
    whole, dot, frac = body.partition(".")
    if len(whole) >= 5 and whole.isdigit():
        whole = f"{int(whole):,}".replace(",", " ")
    return sign + whole + dot + frac


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


def _decimals_of(std: float) -> int:
    """Decimals that keep one significant digit of ``std`` (negative: tens, hundreds ...)."""
    d = -math.floor(math.log10(std))
    if round(std, d) >= 10.0 ** (1 - d):   # 0.96 rounds to 1.0: one digit fewer
        d -= 1
    return d


def _fixed(value: float, decimals: int) -> str:
    if decimals >= 0:
        return _group(f"{value:.{decimals}f}")
    step = 10.0 ** (-decimals)
    return _group(f"{round(value / step) * step:.0f}")


def format_value(value: Any, unit: str = "", *, decimals: int | None = None,
                 digits: int = 4) -> str:
    """One number without an uncertainty.

    Parameters
    ----------
    value : float or None
        ``None`` and non-finite values print as ``-``.
    unit : str
        Appended after a space (``"Hz"``).
    decimals : int, optional
        Fixed decimals (``34.00`` with 2); default ``digits`` significant digits.
    digits : int
        Significant digits when ``decimals`` is not given.
    """
    if value is None or not _finite(value):
        return "-"
    value = float(value)
    if decimals is None:
        if value == 0:
            return _with_unit("0", unit)
        decimals = max(digits - 1 - math.floor(math.log10(abs(value))), 0)
        if abs(value) < 1e-3:
            return _with_unit(f"{value:.{digits - 1}e}", unit)
    return _with_unit(_fixed(value, decimals), unit)


def format_uncertain(value: Any, std: Any, unit: str = "", *, digits: int = 4) -> str:
    """``value ± std unit``, both rounded to the std's first significant digit.

    Parameters
    ----------
    value, std : float or None
        A missing or non-finite std gives the value alone (``digits`` significant digits)
        followed by ``± ?`` when the std is not finite (an undetermined quantity); a zero
        std gives the value alone.
    unit : str
    digits : int
        Significant digits of a value printed without its std.

    Examples
    --------
    >>> format_uncertain(83996.756, 1.507, "N/m")
    '83 997 ± 2 N/m'
    >>> format_uncertain(33.99713, 0.00037, "Hz")
    '33.9971 ± 0.0004 Hz'
    """
    if value is None or not _finite(value):
        return "-"
    if std is None or (_finite(std) and float(std) == 0):
        return format_value(value, unit, digits=digits)
    if not _finite(std):
        return _with_unit(f"{format_value(value, digits=digits)} ± ?", unit)
    return _with_unit(" ± ".join(uncertain_parts(value, std)), unit)


def uncertain_parts(value: Any, std: Any, *, digits: int = 4) -> tuple[str, str]:
    """``(value, std)`` as two strings rounded as :func:`format_uncertain` does, for tables
    with a value column and a std column; the std reads ``-`` where it is missing, zero or
    not finite (the value then keeps ``digits`` significant digits).

    Parameters
    ----------
    value, std : float or None
    digits : int
        Significant digits of a value without a usable std.

    Examples
    --------
    >>> uncertain_parts(83996.756, 1.507)
    ('83 997', '2')
    """
    if value is None or not _finite(value):
        return "-", "-"
    if std is None or not _finite(std) or float(std) == 0:
        return format_value(value, digits=digits), "-"
    d = _decimals_of(abs(float(std)))
    return _fixed(float(value), d), _fixed(abs(float(std)), d)


def parameter_unit(name: str) -> str:
    """The SI unit of a model parameter name (``support.c_x`` -> ``N/m``); "" if unknown."""
    last = name.rsplit(".", 1)[-1]
    return PARAMETER_UNITS.get(last.split("_", 1)[0], "")


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 mode"``, ``"2 modes"`` (``many`` for irregular plurals)."""
    return f"{n} {word if n == 1 else many or word + 's'}"


def jsonable(value: Any) -> Any:
    """``value`` made of JSON's types: numpy scalars and arrays (anything with ``tolist``)
    as Python numbers and lists, numpy bools as ``bool``, NaN and +-inf as ``None``, paths
    and other objects as their ``str``; mapping keys as strings.

    The one conversion of every command's ``--json`` and of the results files (numpy is not
    imported: its types are recognised by their ``tolist``).
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in value]
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "tolist"):                 # numpy array or scalar (bool_, int64, ...)
        return jsonable(value.tolist())
    if isinstance(value, complex):
        return {"real": jsonable(value.real), "imag": jsonable(value.imag)}
    return str(value)


def json_text(value: Any, *, indent: int | None = 2) -> str:
    """Strict JSON (no NaN) of :func:`jsonable` ``(value)``: what every ``--json`` prints."""
    import json

    return json.dumps(jsonable(value), indent=indent, allow_nan=False)
