"""Reading the TOML input files (model, setup, pipeline, support catalogue): one reader.

Each file kind validates its own keys and raises its own error class
(:mod:`hopperid.errors`); the file itself is read here, so a file that is not TOML or not
UTF-8 gets the same one-line message, naming the file, whatever its kind.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any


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
