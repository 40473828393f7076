"""The pipeline file (TOML) loaded into frozen settings.

See docs/pipeline-file.md. Unknown keys are rejected with a message naming the key and the
file; paths are relative to the pipeline file's folder and are stored resolved. Globs are
kept as patterns here and expanded by :func:`resolve_logs` / :func:`resolve_tests`, which
raise when a glob matches nothing.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hopperid.errors import PipelineFileError
from hopperid.settings import (DEFAULT_FREE, METHODS, TIME_BASES, DesignSettings,  # noqa: F401
                               FrfSettings, IdentifySettings, IngestSettings, MarginSettings,
                               ReportSettings, ReviewSettings, UpdateSettings)
from hopperid.tomlfile import ListOf, Number, OneOf, Table, Where, check, read_toml

@dataclass(frozen=True)
class PipelineSection:
    """``[pipeline]``: what to run on.

    Attributes
    ----------
    name : str
    file : Path
        The pipeline file itself (resolved).
    setup : Path
        Test-setup file.
    model : Path or None
        Model file; None: the setup's ``[rig] model``.
    logs : tuple of str
        Absolute glob patterns; one test is all their matches together.
    out : Path
        Default output folder.
    """

    name: str
    file: Path
    setup: Path
    model: Path | None = None
    logs: tuple[str, ...] = ()
    out: Path | None = None


@dataclass(frozen=True)
class CampaignSettings:
    """``[campaign]``: many tests.

    Attributes
    ----------
    tests : tuple of tuple of str
        One entry per test specification: either ``("dir:", pattern)`` (every folder the
        pattern matches is one test) or the log glob patterns of one test.
    logs : tuple of str
        Patterns, relative to each test folder, of the logs of a folder test.
    scheduler : str
        "" for a local cluster, else a scheduler address.
    workers : int
        Local cluster size.
    """

    tests: tuple[tuple[str, ...], ...]
    logs: tuple[str, ...] = ("*.mcap",)
    scheduler: str = ""
    workers: int = 2


@dataclass(frozen=True)
class PipelineSettings:
    """A whole pipeline file. Sections absent from the file take their defaults."""

    pipeline: PipelineSection
    ingest: IngestSettings = field(default_factory=IngestSettings)
    frf: FrfSettings = field(default_factory=FrfSettings)
    identify: IdentifySettings = field(default_factory=IdentifySettings)
    update: UpdateSettings = field(default_factory=UpdateSettings)
    margins: MarginSettings = field(default_factory=MarginSettings)
    report: ReportSettings = field(default_factory=ReportSettings)
    campaign: CampaignSettings | None = None
    review: ReviewSettings = field(default_factory=ReviewSettings)
    design: DesignSettings | None = None

    @property
    def path(self) -> Path:
        """The pipeline file."""
        return self.pipeline.file


def _strings(t: dict[str, Any], key: str, default: tuple[str, ...]) -> tuple[str, ...]:
    value = t.get(key, default)
    return (value,) if isinstance(value, str) else tuple(value)


def _pair(t: dict[str, Any], w: Where, key: str, default: Any) -> Any:
    if key not in t:
        return default
    lo, hi = t[key]
    if not 0 <= lo < hi:
        raise w.at(key).fail(f"must satisfy 0 <= lo < hi, got {t[key]!r}")
    return lo, hi


def _rel(base: Path, text: str) -> Path:
    return (base / text).resolve()


def _pattern(base: Path, text: str) -> str:
    return os.path.normpath(text if os.path.isabs(text) else base / text)


def _pipeline(t: dict[str, Any], w: Where) -> PipelineSection:
    base = Path(w.file).parent
    model, out = t.get("model"), t.get("out")
    return PipelineSection(
        name=t["name"], file=Path(w.file), setup=_rel(base, t["setup"]),
        model=_rel(base, model) if model else None,
        logs=tuple(_pattern(base, p) for p in _strings(t, "logs", ())),
        out=_rel(base, out) if out else None)


def _identify(t: dict[str, Any], w: Where) -> IdentifySettings:
    orders = _pair(t, w, "orders", IdentifySettings.orders)
    if orders is not None and orders[0] < 1:
        raise w.at("orders").fail(f"the lowest order must be >= 1, got {orders[0]}")
    output_only = t.get("output_only")
    operating = t.get("operating_hz")
    if operating is not None and output_only is False:
        raise w.at("operating_hz").fail("only output-only tests use it, and output_only = false")
    return IdentifySettings(method=t.get("method", "plscf"), orders=orders,
                            output_only=output_only,
                            operating_hz=None if operating is None else tuple(operating))


def _update(t: dict[str, Any], w: Where) -> UpdateSettings:
    reg = t.get("regularization", 0.0)
    free = _strings(t, "free", DEFAULT_FREE)
    if len(set(free)) != len(free):
        raise w.at("free").fail(f"duplicate parameter names in {list(free)}")
    exclude = _strings(t, "exclude", ())
    _check_exclusions(exclude, w.at("exclude"))
    return UpdateSettings(free=free, band_hz=_pair(t, w, "band_hz", UpdateSettings.band_hz),
                          regularization=reg, exclude=exclude,
                          gross_errors=t.get("gross_errors", True))


def _check_exclusions(exclude: tuple[str, ...], w: Where) -> None:
    """Each ``exclude`` entry parsed now, not after the identification (a reversed band
    made the run end with "model not updated" and exit 0)."""
    if not exclude:
        return
    from hopperid.errors import UpdateError
    from hopperid.updating.reconcile import parse_exclusion

    for i, text in enumerate(exclude):
        try:
            parse_exclusion(text)
        except UpdateError as exc:
            raise w.at(i).fail(str(exc)) from None


def _operating_band(t: dict[str, Any], w: Where, default: Any) -> Any:
    """``operating_hz`` (a single frequency > 0) or ``band_hz``, not both."""
    if "operating_hz" in t and "band_hz" in t:
        raise w.at("operating_hz").fail("give operating_hz or band_hz, not both")
    if "operating_hz" in t:
        return t["operating_hz"], t["operating_hz"]
    return _pair(t, w, "band_hz", default)


def _margins(t: dict[str, Any], w: Where) -> MarginSettings:
    ratio = t.get("required_ratio", 0.15)
    if not 0 < ratio < 1:
        raise w.at("required_ratio").fail(f"must be in (0, 1), got {ratio}")
    return MarginSettings(band_hz=_operating_band(t, w, MarginSettings.band_hz), required_ratio=ratio)


def _design(t: dict[str, Any], w: Where) -> DesignSettings:
    bounds = t.get("bounds", {})
    for name, pair in bounds.items():
        if not all(v > 0 for v in pair):
            raise w.at("bounds").at(name).fail(f"must be [lo, hi] > 0, got {pair!r}")
    catalogue = t.get("catalogue")
    return DesignSettings(
        band_hz=_operating_band(t, w, None), clearance=t.get("clearance"),
        settle_s=t.get("settle_s"), vary=_strings(t, "vary", DesignSettings.vary),
        bounds=tuple((k, v[0], v[1]) for k, v in bounds.items()),
        robust=t.get("robust", False),
        catalogue=_rel(Path(w.file).parent, catalogue) if catalogue else None,
        across=_across(t, w), margin=t.get("margin"))


def _across(t: dict[str, Any], w: Where) -> tuple[tuple[str, float, float], ...]:
    out = []
    for name, pair in t.get("across", {}).items():
        if not 0 <= pair[0] <= pair[1]:
            raise w.at("across").at(name).fail(f"must be [lo, hi] with 0 <= lo <= hi, got {pair!r}")
        out.append((name, float(pair[0]), float(pair[1])))
    return tuple(out)


def _campaign(t: dict[str, Any], w: Where) -> CampaignSettings:
    base = Path(w.file).parent
    raw = t["tests"]
    if isinstance(raw, str):
        tests: tuple[tuple[str, ...], ...] = (("dir:", _pattern(base, raw)),)
    else:
        tests = tuple(_test_spec(w.at("tests").at(i), base, item) for i, item in enumerate(raw))
    return CampaignSettings(tests=tests, logs=_strings(t, "logs", ("*.mcap",)),
                            scheduler=t.get("scheduler", ""), workers=t.get("workers", 2))


def _test_spec(w: Where, base: Path, item: str | list[str]) -> tuple[str, ...]:
    if isinstance(item, str):
        return ("dir:", _pattern(base, item))
    if not item:
        raise w.fail("must be a folder glob or a non-empty list of log globs, got []")
    return tuple(_pattern(base, p) for p in item)


_GLOBS = (str, ListOf(str))
_BAND = ListOf(float, 2)
_SECTIONS: dict[str, tuple[Table, Callable[[dict[str, Any], Where], Any]]] = {
    "pipeline": (Table({"name": str, "setup": str, "model": str, "logs": _GLOBS, "out": str},
                       required=("name", "setup")), _pipeline),
    "ingest": (Table({"time_base": OneOf(TIME_BASES)}),
               lambda t, w: IngestSettings(t.get("time_base", "interpolate"))),
    "frf": (Table({"band_hz": _BAND}),
            lambda t, w: FrfSettings(_pair(t, w, "band_hz", FrfSettings.band_hz))),
    "identify": (Table({"method": OneOf(METHODS), "orders": ListOf(int, 2), "output_only": bool,
                        "operating_hz": ListOf(Number(above=0))}), _identify),
    "update": (Table({"free": _GLOBS, "band_hz": _BAND, "regularization": Number(at_least=0),
                      "exclude": _GLOBS, "gross_errors": bool}), _update),
    "margins": (Table({"operating_hz": Number(above=0), "band_hz": _BAND, "required_ratio": float}),
                _margins),
    "campaign": (Table({"tests": (str, ListOf(_GLOBS)), "logs": _GLOBS, "scheduler": str,
                        "workers": Number(at_least=1, integer=True)}, required=("tests",)), _campaign),
    "review": (Table({"enabled": bool}), lambda t, w: ReviewSettings(t.get("enabled", True))),
    "design": (Table({"operating_hz": Number(above=0), "band_hz": _BAND,
                      "clearance": Number(above=0, below=1), "settle_s": Number(above=0),
                      "vary": _GLOBS, "bounds": Table(values=_BAND),
                      "robust": bool, "catalogue": str, "across": Table(values=_BAND),
                      "margin": Number(at_least=0, below=0.5)}), _design),
    "report": (Table({"log_frequency": bool, "all_channels": bool}),
               lambda t, w: ReportSettings(t.get("log_frequency", False),
                                           t.get("all_channels", True))),
}
_FILE = Table({name: table for name, (table, _) in _SECTIONS.items()}, required=("pipeline",))


def parse_pipeline(raw: Mapping[str, Any], path: Path) -> PipelineSettings:
    """Validate a loaded TOML document (see :func:`load_pipeline`).

    Parameters
    ----------
    raw : mapping
        The document as ``tomllib`` returns it.
    path : Path
        The file it came from: named in errors; relative paths are resolved against its
        folder.
    """
    top = Where(path, PipelineFileError)
    doc = check(raw, _FILE, top)
    return PipelineSettings(**{name: parse(doc[name], top.at(name))
                               for name, (_, parse) in _SECTIONS.items() if name in doc})


def load_pipeline(path: str | Path) -> PipelineSettings:
    """Read and validate a pipeline TOML file.

    Parameters
    ----------
    path : str or Path
        The pipeline file; relative paths inside it are relative to its folder.

    Raises
    ------
    PipelineFileError
        Invalid TOML, an unknown or missing key, a wrong type or value; the message names
        the file and the key (e.g. ``frf.band_hz``).
    FileNotFoundError
        The file does not exist.
    """
    path = Path(path).resolve()
    return parse_pipeline(read_toml(path, PipelineFileError), path)


def expand(pattern: str, file: Path, what: str = "glob") -> list[Path]:
    """Sorted matches of one glob pattern; a pattern matching nothing is an error.

    Raises
    ------
    PipelineFileError
        Naming the pattern and the pipeline file.
    """
    matches = sorted(Path(p).resolve() for p in glob.glob(pattern, recursive=True))
    if not matches:
        raise PipelineFileError(f"{file}: {what} {pattern!r} matches nothing")
    return matches


def resolve_logs(settings: PipelineSettings) -> list[Path]:
    """The log files of the single test ``[pipeline] logs`` names, in glob order.

    Raises
    ------
    PipelineFileError
        No ``logs`` key, or a glob that matches nothing (naming the glob and the file).
    """
    p = settings.pipeline
    if not p.logs:
        raise PipelineFileError(f"{p.file}: pipeline.logs: missing (required to run one test)")
    logs: list[Path] = []
    for pattern in p.logs:
        logs += [m for m in expand(pattern, p.file, "pipeline.logs glob") if m not in logs]
    return logs
