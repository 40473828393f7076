"""The pipeline file (TOML) loaded into frozen settings.

See docs/pipeline-file.md. Unknown keys are rejected with a message naming the key and the
file; paths are relative to the pipeline file's folder and are stored resolved. Globs are
kept as patterns here and expanded by :func:`resolve_logs` / :func:`resolve_tests`, which
raise when a glob matches nothing.
"""

from __future__ import annotations

import glob
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hopperid.errors import PipelineFileError
from hopperid.tomlfile import read_toml

TIME_BASES = ("strict", "interpolate")
METHODS = ("plscf", "era", "peak")
DEFAULT_FREE = ("support.c_x", "support.c_y", "support.c_z", "support.b_x", "support.b_y",
                "support.b_z", "rod.c", "rod.b")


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
class IngestSettings:
    """``[ingest]``: ``time_base`` is ``"interpolate"`` (default) or ``"strict"``."""

    time_base: str = "interpolate"


@dataclass(frozen=True)
class FrfSettings:
    """``[frf]``: ``band_hz`` [Hz], the band the FRFs are estimated over."""

    band_hz: tuple[float, float] = (2.0, 45.0)


@dataclass(frozen=True)
class IdentifySettings:
    """``[identify]``: ``method`` (plscf | era | peak) and model ``orders`` (lo, hi)."""

    method: str = "plscf"
    orders: tuple[int, int] = (2, 60)


@dataclass(frozen=True)
class UpdateSettings:
    """``[update]``: free parameter names, fit band [Hz], Tikhonov ``regularization`` (>= 0),
    user ``exclude`` list (``"s3.z:38-44"``) and ``gross_errors`` (detect and leave out)."""

    free: tuple[str, ...] = DEFAULT_FREE
    band_hz: tuple[float, float] = (2.0, 45.0)
    regularization: float = 0.0
    exclude: tuple[str, ...] = ()
    gross_errors: bool = True


@dataclass(frozen=True)
class MarginSettings:
    """``[margins]``: the operating frequency [Hz] or band [Hz] and the required ratio.

    ``band_hz`` is ``(operating_hz, operating_hz)`` when a single frequency is given.
    """

    band_hz: tuple[float, float] = (7.957747, 7.957747)
    required_ratio: float = 0.15


@dataclass(frozen=True)
class DesignSettings:
    """``[design]``: design the supports on the updated model (docs/design.md).

    Attributes
    ----------
    band_hz : (float, float) or None
        Operating band [Hz]; None: the ``[margins]`` band.
    clearance : float or None
        Required separation ratio; None: ``[margins] required_ratio``.
    settle_s : float or None
        Settling time to 5 % [s]; None: no settling requirement.
    vary : tuple of str
        Varied parameters (default the six shared support parameters).
    bounds : tuple of (str, float, float)
        Bounds [SI] of some varied parameters.
    robust : bool
        Clear with >= 95 % probability under the update's parameter std.
    catalogue : Path or None
        Mount catalogue (TOML).
    """

    band_hz: tuple[float, float] | None = None
    clearance: float | None = None
    settle_s: float | None = None
    vary: tuple[str, ...] = ("support.c_x", "support.c_y", "support.c_z", "support.b_x",
                             "support.b_y", "support.b_z")
    bounds: tuple[tuple[str, float, float], ...] = ()
    robust: bool = False
    catalogue: Path | None = None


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
class ReviewSettings:
    """``[review]``: ``enabled`` writes review.rrd."""

    enabled: bool = True


@dataclass(frozen=True)
class ReportSettings:
    """``[report]``: ``log_frequency`` draws FRFs on a log-frequency axis;
    ``all_channels`` adds the small-multiples figure of every channel per test."""

    log_frequency: bool = False
    all_channels: bool = True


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


class _Reader:
    """Typed access to one TOML table, failing with the file and the dotted key."""

    def __init__(self, path: Path, where: str, raw: Any, allowed: tuple[str, ...]):
        self.path, self.where = path, where
        if not isinstance(raw, Mapping):
            raise self.fail("", f"must be a table, got {type(raw).__name__}")
        for key in raw:
            if key not in allowed:
                raise self.fail(key, f"unknown key (allowed: {', '.join(allowed)})")
        self.raw = raw

    def fail(self, key: str, why: str) -> PipelineFileError:
        name = f"{self.where}.{key}" if key else self.where
        return PipelineFileError(f"{self.path}: [{name}]: {why}" if not key
                                 else f"{self.path}: {name}: {why}")

    def get(self, key: str, kind: type | tuple[type, ...], default: Any = None) -> Any:
        if key not in self.raw:
            return default
        value = self.raw[key]
        ok = isinstance(value, kind) and not (isinstance(value, bool) and kind in (int, float, (int, float)))
        if not ok:
            names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            raise self.fail(key, f"must be {names}, got {type(value).__name__} {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, got {value!r}")
        return value

    def required(self, key: str, kind: type | tuple[type, ...]) -> Any:
        if key not in self.raw:
            raise self.fail(key, "missing (required)")
        return self.get(key, kind)

    def strings(self, key: str, default: tuple[str, ...]) -> tuple[str, ...]:
        value = self.get(key, (str, list), default)
        items = (value,) if isinstance(value, str) else tuple(value)
        if not all(isinstance(v, str) for v in items):
            raise self.fail(key, f"must be a list of strings, got {value!r}")
        return items

    def pair(self, key: str, kind: type, default: tuple) -> tuple:
        value = self.get(key, list, None)
        if value is None:
            return default
        if len(value) != 2 or not all(isinstance(v, kind if kind is int else (int, float))
                                      and not isinstance(v, bool) for v in value):
            raise self.fail(key, f"must be two {kind.__name__}s [lo, hi], got {value!r}")
        lo, hi = kind(value[0]), kind(value[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
            raise self.fail(key, f"must satisfy 0 <= lo < hi, got {value!r}")
        return lo, hi

    def choice(self, key: str, choices: tuple[str, ...], default: str) -> str:
        value = self.get(key, str, default)
        if value not in choices:
            raise self.fail(key, f"{value!r} is not one of {', '.join(choices)}")
        return value


def _rel(base: Path, text: str) -> Path:
    return (base / text).resolve()


def _pattern(base: Path, text: str) -> str:
    return os.path.normpath(text if os.path.isabs(text) else base / text)


def _pipeline(r: _Reader) -> PipelineSection:
    base = r.path.parent
    model = r.get("model", str)
    out = r.get("out", str)
    logs = r.strings("logs", ())
    return PipelineSection(
        name=r.required("name", str), file=r.path, setup=_rel(base, r.required("setup", str)),
        model=_rel(base, model) if model else None,
        logs=tuple(_pattern(base, p) for p in logs), out=_rel(base, out) if out else None)


def _identify(r: _Reader) -> IdentifySettings:
    orders = r.pair("orders", int, IdentifySettings.orders)
    if orders[0] < 1:
        raise r.fail("orders", f"the lowest order must be >= 1, got {orders[0]}")
    return IdentifySettings(method=r.choice("method", METHODS, "plscf"), orders=orders)


def _update(r: _Reader) -> UpdateSettings:
    reg = float(r.get("regularization", (int, float), 0.0))
    if reg < 0:
        raise r.fail("regularization", f"must be >= 0, got {reg}")
    free = r.strings("free", DEFAULT_FREE)
    if len(set(free)) != len(free):
        raise r.fail("free", f"duplicate parameter names in {list(free)}")
    return UpdateSettings(free=free, band_hz=r.pair("band_hz", float, UpdateSettings.band_hz),
                          regularization=reg, exclude=r.strings("exclude", ()),
                          gross_errors=bool(r.get("gross_errors", bool, True)))


def _margins(r: _Reader) -> MarginSettings:
    if "operating_hz" in r.raw and "band_hz" in r.raw:
        raise r.fail("operating_hz", "give operating_hz or band_hz, not both")
    ratio = float(r.get("required_ratio", (int, float), 0.15))
    if not 0 < ratio < 1:
        raise r.fail("required_ratio", f"must be in (0, 1), got {ratio}")
    if "operating_hz" in r.raw:
        f = float(r.get("operating_hz", (int, float)))
        if f <= 0:
            raise r.fail("operating_hz", f"must be > 0, got {f}")
        return MarginSettings(band_hz=(f, f), required_ratio=ratio)
    return MarginSettings(band_hz=r.pair("band_hz", float, MarginSettings.band_hz),
                          required_ratio=ratio)


def _positive(r: _Reader, key: str, below: float | None = None) -> float | None:
    if key not in r.raw:
        return None
    value = float(r.get(key, (int, float)))
    if not value > 0 or (below is not None and not value < below):
        raise r.fail(key, f"must be > 0{'' if below is None else f' and < {below:g}'}, got {value}")
    return value


def _design(r: _Reader) -> DesignSettings:
    if "operating_hz" in r.raw and "band_hz" in r.raw:
        raise r.fail("operating_hz", "give operating_hz or band_hz, not both")
    f = _positive(r, "operating_hz")
    band = (f, f) if f is not None else r.pair("band_hz", float, None)
    bounds = r.get("bounds", Mapping, {})
    for name, pair in bounds.items():
        if not (isinstance(pair, list) and len(pair) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in pair)):
            raise r.fail(f"bounds.{name}", f"must be [lo, hi] > 0, got {pair!r}")
    catalogue = r.get("catalogue", str)
    return DesignSettings(
        band_hz=band, clearance=_positive(r, "clearance", 1.0), settle_s=_positive(r, "settle_s"),
        vary=r.strings("vary", DesignSettings.vary),
        bounds=tuple((k, float(v[0]), float(v[1])) for k, v in bounds.items()),
        robust=r.get("robust", bool, False),
        catalogue=_rel(r.path.parent, catalogue) if catalogue else None)


def _campaign(r: _Reader) -> CampaignSettings:
    base = r.path.parent
    raw = r.required("tests", (str, list))
    if isinstance(raw, str):
        tests: tuple[tuple[str, ...], ...] = (("dir:", _pattern(base, raw)),)
    else:
        tests = tuple(_test_spec(r, base, i, item) for i, item in enumerate(raw))
    workers = r.get("workers", int, 2)
    if workers < 1:
        raise r.fail("workers", f"must be >= 1, got {workers}")
    return CampaignSettings(tests=tests, logs=r.strings("logs", ("*.mcap",)),
                            scheduler=r.get("scheduler", str, ""), workers=workers)


def _test_spec(r: _Reader, base: Path, i: int, item: Any) -> tuple[str, ...]:
    if isinstance(item, str):
        return ("dir:", _pattern(base, item))
    if isinstance(item, list) and item and all(isinstance(p, str) for p in item):
        return tuple(_pattern(base, p) for p in item)
    raise r.fail(f"tests[{i}]", f"must be a folder glob or a list of log globs, got {item!r}")


_SECTIONS: dict[str, tuple[tuple[str, ...], Callable[[_Reader], Any]]] = {
    "pipeline": (("name", "setup", "model", "logs", "out"), _pipeline),
    "ingest": (("time_base",), lambda r: IngestSettings(r.choice("time_base", TIME_BASES, "interpolate"))),
    "frf": (("band_hz",), lambda r: FrfSettings(r.pair("band_hz", float, FrfSettings.band_hz))),
    "identify": (("method", "orders"), _identify),
    "update": (("free", "band_hz", "regularization", "exclude", "gross_errors"), _update),
    "margins": (("operating_hz", "band_hz", "required_ratio"), _margins),
    "campaign": (("tests", "logs", "scheduler", "workers"), _campaign),
    "review": (("enabled",), lambda r: ReviewSettings(r.get("enabled", bool, True))),
    "design": (("operating_hz", "band_hz", "clearance", "settle_s", "vary", "bounds", "robust",
                "catalogue"), _design),
    "report": (("log_frequency", "all_channels"),
               lambda r: ReportSettings(r.get("log_frequency", bool, False),
                                        r.get("all_channels", bool, True))),
}


def parse_pipeline(raw: Mapping[str, Any], path: Path) -> PipelineSettings:
    """Validate a loaded TOML document (see :func:`load_pipeline`)."""
    for key in raw:
        if key not in _SECTIONS:
            raise PipelineFileError(f"{path}: {key}: unknown key (allowed sections: "
                                    f"{', '.join(_SECTIONS)})")
    if "pipeline" not in raw:
        raise PipelineFileError(f"{path}: [pipeline]: missing (required)")
    parsed = {name: parse(_Reader(path, name, raw[name], keys))
              for name, (keys, parse) in _SECTIONS.items() if name in raw}
    return PipelineSettings(**parsed)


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
