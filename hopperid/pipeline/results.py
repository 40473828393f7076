"""One test's results: the :class:`TestResult` contract and its files.

``results.json`` (the document), ``modes.csv`` (one row per identified mode),
``arrays.npz`` (FRFs, stabilization diagram) and ``updated_model.toml``. The document's
schema is in docs/pipeline-file.md; non-finite numbers are written as JSON ``null``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from hopperid.formatting import jsonable

REQUIRED_KEYS = ("pipeline", "inputs", "modes", "verdict")
#: ``model_mode``, ``mac`` and ``initial_model_frequency_hz`` name the starting (initial)
#: model's mode the identified one pairs with; ``updated_model_*`` the updated model's mode
#: paired with that one by the update (empty without an update).
MODE_COLUMNS = ("frequency_hz", "damping_ratio", "frequency_std_hz", "damping_ratio_std",
                "mpc", "mac", "model_mode", "initial_model_frequency_hz", "updated_model_mode",
                "updated_model_frequency_hz")
FILES = {"document": "results.json", "modes": "modes.csv", "arrays": "arrays.npz",
         "model": "updated_model.toml"}


@dataclass(frozen=True)
class TestResult:
    """Everything one test produced.

    Attributes
    ----------
    document : dict
        JSON-serializable results (schema in docs/pipeline-file.md).
    arrays : dict of str to ndarray
        ``frf.<key>.frequency_hz`` [Hz], ``frf.<key>.H`` (complex, ``[channel, input, f]``),
        ``frf.<key>.coherence``, ``frf.<key>.model_initial``, ``frf.<key>.model_updated``,
        ``stabilization.order``, ``.frequency_hz`` [Hz], ``.damping_ratio``, ``.stable``.
    updated_model_toml : str
        The updated model file's text ("" when nothing was updated).
    review_inputs : object or None
        Passed to ``hopperid.review.write_review`` unchanged.
    warnings : tuple of str
    """

    __test__ = False  # not a pytest class, despite the name

    document: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    updated_model_toml: str = ""
    review_inputs: object | None = None
    warnings: tuple[str, ...] = ()


def check_result(result: TestResult) -> None:
    """Raise ``ValueError`` naming the first missing document key or a non-array entry."""
    if not isinstance(result, TestResult):
        raise ValueError(f"process_test must return a TestResult, got {type(result).__name__}")
    missing = [k for k in REQUIRED_KEYS if k not in result.document]
    if missing:
        raise ValueError(f"results document has no {missing[0]!r} key "
                         f"(keys: {', '.join(result.document)})")
    for key, value in result.arrays.items():
        if not isinstance(value, np.ndarray):
            raise ValueError(f"arrays[{key!r}] must be an ndarray, got {type(value).__name__}")


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def modes_table(document: dict[str, Any]) -> pd.DataFrame:
    """One row per identified mode: ``mode`` and ``model_mode`` (1-based), the mode columns,
    ``shape.<coord>``."""
    import pandas as pd  # on use: a cached run reads no table (pandas is 0.5 s to import)

    rows = []
    for i, mode in enumerate(document.get("modes", []), start=1):
        row: dict[str, Any] = {"mode": i}
        row.update({c: mode.get(c) for c in MODE_COLUMNS})
        row.update({f"shape.{k}": v for k, v in (mode.get("shape") or {}).items()})
        rows.append(row)
    return pd.DataFrame(rows, columns=None if rows else ["mode", *MODE_COLUMNS])


def write_results(result: TestResult, out_dir: str | Path) -> dict[str, Path]:
    """Write results.json, modes.csv, arrays.npz and updated_model.toml into ``out_dir``.

    Parameters
    ----------
    result : TestResult
    out_dir : str or Path
        Created when missing.

    Returns
    -------
    dict of str to Path
        ``{"document", "modes", "arrays", "model"}``; "model" only when the result has one.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / name for k, name in FILES.items()}
    _atomic_write(paths["document"], json.dumps(jsonable(result.document), indent=2,
                                                allow_nan=False) + "\n")
    modes_table(result.document).to_csv(paths["modes"], index=False)
    np.savez_compressed(paths["arrays"], **result.arrays)
    if result.updated_model_toml:
        _atomic_write(paths["model"], result.updated_model_toml)
    else:
        paths.pop("model")
        if (out / FILES["model"]).exists():
            (out / FILES["model"]).unlink()
    return paths


def read_results(out_dir: str | Path) -> TestResult:
    """Read back what :func:`write_results` wrote (``review_inputs`` is None).

    Raises
    ------
    FileNotFoundError
        No results.json in ``out_dir``.
    """
    out = Path(out_dir)
    document = json.loads((out / FILES["document"]).read_text(encoding="utf-8"))
    arrays: dict[str, np.ndarray] = {}
    if (out / FILES["arrays"]).exists():
        with np.load(out / FILES["arrays"], allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    model = out / FILES["model"]
    text = model.read_text(encoding="utf-8") if model.exists() else ""
    return TestResult(document=document, arrays=arrays, updated_model_toml=text,
                      warnings=tuple(document.get("warnings", ())))
