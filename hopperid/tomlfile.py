"""Reading and checking the TOML input files (model, setup, pipeline, support catalogue).

One reader and one table-schema checker for every file kind. The file is read by
:func:`read_toml`; its structure (required and optional keys, types, number bounds,
unknown keys, nested tables and arrays of tables) is checked by :func:`check` against a
schema made of :class:`Table`, :class:`ListOf`, :class:`OneOf`, :class:`Number` and Python
types. Every message has the form ``FILE: section.key: what is wrong`` and is raised as the
file kind's own error class (:mod:`hopperid.errors`), so callers catch what they did
before. What a schema cannot say (a relation between keys, a bound that depends on other
values) the file kind checks itself, failing through :meth:`Where.fail` with the same
wording.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union


def read_toml(path: str | Path, error: type[Exception]) -> dict[str, Any]:
    """The parsed document of a TOML file.

    Parameters
    ----------
    path : str or Path
        The file.
    error : type
        The file kind's exception class (e.g. :class:`~hopperid.errors.ModelFileError`).

    Raises
    ------
    error
        Not valid TOML, or not UTF-8 text; the message starts with the file name.
    FileNotFoundError
        The file does not exist.
    """
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); "
                    "save the file as UTF-8") from None


@dataclass(frozen=True)
class Where:
    """A place in a file: the file, its error class and the dotted key (``sensor[1].axes``).

    Attributes
    ----------
    file : str or Path
        The file named in messages.
    error : type
        The file kind's exception class.
    key : str
        The dotted key; "" is the whole document ("top level" in messages).
    """

    file: str | Path
    error: type[Exception]
    key: str = ""

    def at(self, key: str | int) -> Where:
        """The place of a sub-key (a str) or of an array item (an int)."""
        sub = f"[{key}]" if isinstance(key, int) else (f".{key}" if self.key else key)
        return Where(self.file, self.error, f"{self.key}{sub}")

    def fail(self, why: str) -> Exception:
        """The error ``FILE: key: why`` (to raise)."""
        return self.error(f"{self.file}: {self.key or 'top level'}: {why}")


@dataclass(frozen=True)
class Table:
    """A TOML table of known keys.

    Attributes
    ----------
    keys : mapping
        Key -> its kind (a type, a tuple of types, :class:`Table`, :class:`ListOf` or
        :class:`OneOf`); any other key is refused, naming the allowed ones.
    required : tuple of str
        Keys that must be present.
    values : kind or None
        For a table of free keys (e.g. ``[provenance]``): every value's kind; ``keys``
        is then empty.
    """

    keys: Mapping[str, Any] = field(default_factory=dict)
    required: tuple[str, ...] = ()
    values: Any = None


@dataclass(frozen=True)
class ListOf:
    """A TOML array whose items all have one kind, optionally of a fixed length.

    Attributes
    ----------
    item : kind
        The items' kind.
    length : int or None
        The required number of items (None: any).
    """

    item: Any
    length: int | None = None


@dataclass(frozen=True)
class OneOf:
    """A string from a fixed set.

    Attributes
    ----------
    choices : tuple of str
    """

    choices: tuple[str, ...]


@dataclass(frozen=True)
class Number:
    """A finite number (a TOML integer or float, not a boolean) within bounds.

    Attributes
    ----------
    above, at_least, below : float or None
        ``value > above``, ``value >= at_least``, ``value < below`` (None: no bound).
    integer : bool
        A TOML integer only (returned as int); otherwise returned as float.
    """

    above: float | None = None
    at_least: float | None = None
    below: float | None = None
    integer: bool = False

    def bounds(self) -> str:
        """The bounds as messages state them: ``> 0 and < 1``."""
        parts = [f"{op} {v:g}" for op, v in ((">", self.above), (">=", self.at_least),
                                               ("<", self.below)) if v is not None]
        return " and ".join(parts)

    def holds(self, value: float) -> bool:
        """Whether ``value`` is within the bounds."""
        return ((self.above is None or value > self.above)
                and (self.at_least is None or value >= self.at_least)
                and (self.below is None or value < self.below))


Kind = Union[type, tuple, Table, ListOf, OneOf, Number]
_NAMES = {str: "str", int: "int", float: "int or float", bool: "bool", list: "list",
          dict: "table"}


def kind_name(kind: Kind) -> str:
    """How a kind is named in messages (``float``: "int or float", a Table: "table")."""
    if isinstance(kind, tuple):
        return " or ".join(kind_name(k) for k in kind)
    if isinstance(kind, Table):
        return "table"
    if isinstance(kind, ListOf):
        return "list"
    if isinstance(kind, OneOf):
        return "str"
    if isinstance(kind, Number):
        return "int" if kind.integer else "int or float"
    return _NAMES.get(kind, kind.__name__)


def _matches(value: Any, kind: Kind) -> bool:
    if isinstance(kind, tuple):
        return any(_matches(value, k) for k in kind)
    if isinstance(kind, Table):
        return isinstance(value, Mapping)
    if isinstance(kind, ListOf):
        return isinstance(value, list)
    if isinstance(kind, OneOf):
        return isinstance(value, str)
    if isinstance(kind, Number):
        return _matches(value, int if kind.integer else float)
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind is dict:
        return isinstance(value, Mapping)
    return isinstance(value, kind)


def check(raw: Any, kind: Kind, where: Where) -> Any:
    """Check a parsed TOML value against its kind.

    Parameters
    ----------
    raw : any
        The value as ``tomllib`` returns it (the whole document for a top-level
        :class:`Table`).
    kind : type, tuple of types, Table, ListOf, OneOf or Number
        What it must be. ``float`` accepts TOML integers too and must be finite; ``int``
        and ``float`` refuse booleans; a :class:`Number` is a ``float`` (or ``int``) within
        its bounds.
    where : Where
        The value's place, named in errors.

    Returns
    -------
    any
        The value, with every ``float`` as a Python float and every table a dict.

    Raises
    ------
    Exception
        ``where.error``: ``FILE: key: what is wrong``, for a wrong type, a non-finite
        number, a number out of its bounds (``must be >= 0, got -1.0``), a string out of
        its choices, a list of the wrong length, an unknown key
        (listing the allowed ones) or a missing required key.
    """
    if not _matches(raw, kind):
        raise where.fail(f"must be {kind_name(kind)}, got {type(raw).__name__} {raw!r}")
    if isinstance(kind, tuple):
        kind = next(k for k in kind if _matches(raw, k))
    if isinstance(kind, Table):
        return _check_table(raw, kind, where)
    if isinstance(kind, ListOf):
        if kind.length is not None and len(raw) != kind.length:
            what = "numbers" if kind.item is float else f"items ({kind_name(kind.item)})"
            raise where.fail(f"must be {kind.length} {what}, got {raw!r}")
        return [check(v, kind.item, where.at(i)) for i, v in enumerate(raw)]
    if isinstance(kind, OneOf) and raw not in kind.choices:
        raise where.fail(f"{raw!r} is not one of {', '.join(kind.choices)}")
    if isinstance(kind, Number):
        value = check(raw, int if kind.integer else float, where)
        if not kind.holds(value):
            raise where.fail(f"must be {kind.bounds()}, got {value!r}")
        return value
    if kind is float:
        if not math.isfinite(raw):
            raise where.fail(f"must be a finite number, got {raw!r}")
        return float(raw)
    return raw


def _check_table(raw: Mapping, table: Table, where: Where) -> dict[str, Any]:
    if table.values is not None:
        return {k: check(v, table.values, where.at(k)) for k, v in raw.items()}
    for key in raw:
        if key not in table.keys:
            raise where.at(key).fail(f"unknown key (allowed: {', '.join(table.keys)})")
    for key in table.required:
        if key not in raw:
            raise where.at(key).fail("missing (required)")
    return {k: check(v, table.keys[k], where.at(k)) for k, v in raw.items()}
