"""The review inputs as one file (``review-inputs.npz``), so that ``hopperid review DIR``
needs nothing but the results folder: no pipeline cache, no pickle, no pipeline import.

Every :class:`~hopperid.review.inputs.ReviewInputs` part is a frozen dataclass of arrays,
strings, numbers, tuples of those and nested parts. :func:`save_inputs` writes each array
as one ``.npz`` entry and the structure as a JSON manifest (entry ``__manifest__``) that
names the entries; :func:`load_inputs` rebuilds the dataclasses (their ``__post_init__``
checks the shapes again). Arrays are stored as they are: the raw signals stay in the
results, the recording holds a decimated copy.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.errors import SignalError
from hopperid.review import inputs as _inputs

#: File name of the review inputs in a pipeline result folder.
INPUTS_FILE = "review-inputs.npz"
FORMAT = 1
_CLASSES = {c.__name__: c for c in (_inputs.StreamTrace, _inputs.FrfReview, _inputs.StabilizationReview,
                                    _inputs.ModalReview, _inputs.Geometry, _inputs.ShapeAnimation,
                                    _inputs.UpdateHistory, _inputs.SpectraReview,
                                    _inputs.ReviewInputs)}


def _encode(value: Any, arrays: dict[str, np.ndarray]) -> Any:
    if dataclasses.is_dataclass(value) and type(value).__name__ in _CLASSES:
        return {"class": type(value).__name__,
                "fields": {f.name: _encode(getattr(value, f.name), arrays) for f in dataclasses.fields(value)}}
    if isinstance(value, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = value
        return {"array": key}
    if isinstance(value, tuple):
        return {"tuple": [_encode(v, arrays) for v in value]}
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    raise SignalError(f"review inputs: cannot store a {type(value).__name__}")


def _decode(node: Any, npz: Any) -> Any:
    if not isinstance(node, dict):
        return node
    if "array" in node:
        return np.asarray(npz[node["array"]])
    if "tuple" in node:
        return tuple(_decode(v, npz) for v in node["tuple"])
    cls = _CLASSES[node["class"]]
    return cls(**{k: _decode(v, npz) for k, v in node["fields"].items()})


def save_inputs(inputs: _inputs.ReviewInputs, path: str | Path) -> Path:
    """Write ``inputs`` to ``path`` (compressed ``.npz``, no pickled objects).

    Written to a temporary name and renamed, so a reader never sees half a file.

    Parameters
    ----------
    inputs : ReviewInputs
        What the recording shows (signals, FRFs, modes, update).
    path : str or Path
        The ``.npz`` file to write (``review-inputs.npz`` beside a run's ``review.rrd``).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    manifest = {"format": FORMAT, "inputs": _encode(inputs, arrays)}
    tmp = path.with_name(f".{path.name}.tmp.npz")
    np.savez_compressed(tmp, __manifest__=np.array(json.dumps(manifest)), **arrays)
    tmp.replace(path)
    return path


def load_inputs(path: str | Path) -> _inputs.ReviewInputs:
    """Read what :func:`save_inputs` wrote.

    Parameters
    ----------
    path : str or Path
        A ``review-inputs.npz`` file.

    Returns
    -------
    ReviewInputs

    Raises
    ------
    SignalError
        ``path`` is not a review-inputs file, or of another format version.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            manifest = json.loads(str(npz["__manifest__"][()]))
            if manifest.get("format") != FORMAT:
                raise SignalError(f"{path}: review inputs format {manifest.get('format')!r}, "
                                  f"this hopperid reads {FORMAT}; re-run the pipeline")
            return _decode(manifest["inputs"], npz)
    except (KeyError, ValueError, OSError) as exc:
        raise SignalError(f"{path}: not a hopperid review-inputs file ({exc})") from exc
