"""Universal-file functions assembled into the project's structures.

:func:`frf_set` puts FRFs (function type 4) and their coherences (6) of one or more files
into an :class:`~hopperid.frf.FrfEstimate` ``H[response, reference, frequency]`` with the
DOF of every row and column; :func:`spectra_set` does the same for auto/cross spectra and
PSDs; :func:`time_histories` stacks time responses (1) on their common time axis. Nothing
is resampled: functions on different abscissas, or a response/reference grid with holes,
are errors naming the datasets.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hopperid.errors import LogFormatError
from hopperid.exchange.read import Dof, UffFunction
from hopperid.frf import FrfEstimate

#: (length, force, time) exponents of FRF units -> the FRF's name.
FRF_TYPES = {(1, -1, 0): "receptance", (1, -1, -1): "mobility", (1, -1, -2): "accelerance"}


@dataclass(frozen=True, eq=False)
class FrfSet:
    """Measured FRFs with the DOF of each row and column.

    Attributes
    ----------
    estimate : FrfEstimate
        ``H[response, reference, frequency]`` in SI; ``coherence`` from the files'
        coherence functions (NaN where a file has none); ``H_variance`` NaN (a file does
        not carry it); ``n_averages`` 0 (unknown).
    responses, references : tuple of Dof
    unit : str
        SI unit of H ("m/(N s^2)" for accelerance).
    frf_type : str
        "accelerance", "mobility", "receptance" or "other".
    sources : tuple of str
        ``"FILE: dataset N"`` of each FRF, in reading order.
    """

    estimate: FrfEstimate
    responses: tuple[Dof, ...]
    references: tuple[Dof, ...]
    unit: str
    frf_type: str
    sources: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class SpectraSet:
    """Auto/cross spectra or PSDs ``S[response, reference, frequency]`` (SI)."""

    frequency_hz: np.ndarray
    S: np.ndarray
    responses: tuple[Dof, ...]
    references: tuple[Dof, ...]
    kind: str
    unit: str


@dataclass(frozen=True, eq=False)
class TimeHistory:
    """Time responses on one time axis.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        [s], as stored (even or uneven).
    values : ndarray, shape (n_channels, n)
        SI.
    channels : tuple of Dof
    units : tuple of str
    """

    time_s: np.ndarray
    values: np.ndarray
    channels: tuple[Dof, ...]
    units: tuple[str, ...]


def _where(fn: UffFunction) -> str:
    return f"{fn.source}: dataset {fn.index}"


def _common_abscissa(functions: Sequence[UffFunction], what: str) -> np.ndarray:
    x = functions[0].abscissa
    for fn in functions[1:]:
        if fn.abscissa.shape != x.shape or not np.allclose(fn.abscissa, x, rtol=1e-9,
                                                           atol=1e-12 * abs(x[-1])):
            raise LogFormatError(f"{_where(fn)}: its abscissa ({fn.abscissa.size} points, "
                                 f"{fn.abscissa[0]:g}..{fn.abscissa[-1]:g}) differs from that "
                                 f"of {_where(functions[0])} ({x.size} points, {x[0]:g}.."
                                 f"{x[-1]:g}); the {what} cannot share one axis (not resampled)")
    return x


def _grid(functions: Sequence[UffFunction], what: str
          ) -> tuple[np.ndarray, tuple[Dof, ...], tuple[Dof, ...]]:
    """``values[response, reference, x]`` of functions filling a complete grid."""
    rows = tuple(sorted({fn.response for fn in functions}))
    cols = tuple(sorted({fn.reference for fn in functions}))
    x = _common_abscissa(functions, what)
    out = np.full((len(rows), len(cols), x.size), np.nan, dtype=complex)
    seen: dict[tuple[Dof, Dof], UffFunction] = {}
    for fn in functions:
        key = (fn.response, fn.reference)
        if key in seen:
            raise LogFormatError(f"{_where(fn)}: a second {what} from reference "
                                 f"{fn.reference.label} at response {fn.response.label} "
                                 f"(the first is {_where(seen[key])})")
        seen[key] = fn
        out[rows.index(fn.response), cols.index(fn.reference)] = fn.values
    missing = [(r, c) for r in rows for c in cols if (r, c) not in seen]
    if missing:
        r, c = missing[0]
        raise LogFormatError(f"{functions[0].source}: {len(missing)} of {len(rows) * len(cols)} "
                             f"response/reference pairs of the {what} are missing (first: "
                             f"response {r.label}, reference {c.label}); hopperid needs every "
                             "response for every reference")
    return out, rows, cols


def _one_unit(functions: Sequence[UffFunction], what: str) -> UffFunction:
    first = functions[0]
    for fn in functions[1:]:
        if fn.dimension != first.dimension:
            raise LogFormatError(f"{_where(fn)}: {what} in {fn.unit}, but "
                                 f"{_where(first)} is in {first.unit}")
    return first


def frf_set(functions: Sequence[UffFunction]) -> FrfSet:
    """The FRFs and coherences among ``functions`` (of one or more files) as one set.

    Raises
    ------
    LogFormatError
        No FRF; FRFs in different units or on different frequency lines; a missing
        response/reference pair; a duplicate.
    """
    frfs = [fn for fn in functions if fn.kind == "frf"]
    if not frfs:
        kinds = sorted({fn.kind for fn in functions}) or ["none"]
        source = functions[0].source if functions else "the files"
        raise LogFormatError(f"{source}: no FRF (function type 4) among the functions "
                             f"(found: {', '.join(kinds)})")
    first = _one_unit(frfs, "FRF")
    H, rows, cols = _grid(frfs, "FRFs")
    f = frfs[0].abscissa
    coherence = _coherence([fn for fn in functions if fn.kind == "coherence"], rows, cols, f)
    estimate = FrfEstimate(f, H, coherence, 0, np.full(H.shape, np.nan), "file", "unknown",
                           {"sources": [_where(fn) for fn in frfs],
                            "unit_source": sorted({fn.unit_source for fn in frfs})})
    return FrfSet(estimate, rows, cols, first.unit, FRF_TYPES.get(first.dimension, "other"),
                  tuple(_where(fn) for fn in frfs))


def _coherence(cohs: Sequence[UffFunction], rows: tuple[Dof, ...], cols: tuple[Dof, ...],
               f: np.ndarray) -> np.ndarray:
    """Coherence per response: the file's (ordinary with one reference, else the one
    whose reference is 0: multiple coherence); NaN where there is none."""
    out = np.full((len(rows), f.size), np.nan)
    for fn in cohs:
        if fn.response not in rows or fn.abscissa.shape != f.shape:
            continue
        if len(cols) == 1 or fn.reference == Dof(0, 0):
            out[rows.index(fn.response)] = np.clip(fn.values.real, 0.0, 1.0)
    return out


def spectra_set(functions: Sequence[UffFunction]) -> SpectraSet:
    """Auto spectra, cross spectra and PSDs among ``functions`` as ``S[resp, ref, f]``."""
    spectra = [fn for fn in functions if fn.kind in ("auto_spectrum", "cross_spectrum", "psd")]
    if not spectra:
        raise LogFormatError("no auto/cross spectrum or PSD among the functions")
    first = _one_unit(spectra, "spectra")
    S, rows, cols = _grid(spectra, "spectra")
    kind = "psd" if all(fn.kind == "psd" for fn in spectra) else "spectrum"
    return SpectraSet(spectra[0].abscissa, S, rows, cols, kind, first.unit)


def time_histories(functions: Sequence[UffFunction]) -> TimeHistory:
    """The time responses among ``functions`` on their common time axis.

    Warns
    -----
    UserWarning
        Two series share a channel label (response node and direction): both are kept, in
        file order, and named.
    """
    series = [fn for fn in functions if fn.kind == "time"]
    if not series:
        raise LogFormatError("no time response (function type 1) among the functions")
    seen: dict[Dof, UffFunction] = {}
    for fn in series:
        if fn.response in seen:
            warnings.warn(f"{_where(fn)}: channel {fn.response.label} again (also "
                          f"{_where(seen[fn.response])}): both kept, in file order",
                          stacklevel=2)
        seen.setdefault(fn.response, fn)
    t = _common_abscissa(series, "time responses")
    values = np.stack([fn.values for fn in series])
    if np.iscomplexobj(values) and not np.any(values.imag):
        values = values.real
    return TimeHistory(t, values, tuple(fn.response for fn in series),
                       tuple(fn.unit for fn in series))
