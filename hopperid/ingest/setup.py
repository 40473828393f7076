"""The test-setup file (TOML): which topic is which sensor or excitation, and where.

See docs/setup-file.md. Unknown keys are rejected with a message naming the key and the
file; paths are relative to the setup file's folder. Body names and dofs are kept as
strings: they are checked against the model later, by the stages that use the model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hopperid.errors import SetupFileError
from hopperid.tomlfile import ListOf, Number, OneOf, Table, Where, check, read_toml

AXES = ("x", "y", "z", "-x", "-y", "-z")
DEFAULT_SENSOR_FIELDS = ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z")
#: Declared tolerances by default (1 sigma): 2 % sensitivity (a calibrated accelerometer's
#: 1-2 %), 5 mm mounting, 0.5 ms DAQ delay. ``[rig]`` may set them for every sensor, a
#: ``[[sensor]]`` for itself.
DEFAULT_TOLERANCES = {"sensitivity_tolerance": 0.02, "mounting_tolerance_m": 0.005,
                      "delay_tolerance_s": 5e-4}
_SENSOR = Table({"name": str, "topic": str, "body": str, "position_m": ListOf(float, 3),
                 "axes": ListOf(OneOf(AXES)), "fields": ListOf(str),
                 "full_scale_m_s2": Number(above=0), "noise_density_m_s2_rt_hz": Number(at_least=0),
                 "bits": Number(above=0, integer=True),
                 **dict.fromkeys(DEFAULT_TOLERANCES, Number(above=0))},
                required=("name", "topic", "body", "position_m", "axes"))
_EXCITATION = Table({"name": str, "topic": str, "fields": ListOf(str), "dof": str, "body": str,
                     "point_m": ListOf(float, 3), "axes": ListOf(OneOf(AXES)),
                     "full_scale_n": Number(above=0)},
                    required=("name", "topic", "fields"))
_SETUP = Table({"rig": Table({"model": str, **dict.fromkeys(DEFAULT_TOLERANCES, Number(above=0))},
                              required=("model",)), "sensor": ListOf(_SENSOR),
                "excitation": ListOf(_EXCITATION)}, required=("rig",))


@dataclass(frozen=True)
class Sensor:
    """An accelerometer (Imu topic).

    Attributes
    ----------
    name, topic, body : str
    position_m : tuple of 3 float
        Position in the hopper frame at rest [m].
    axes : tuple of 3 str
        The hopper axis each sensor axis points along (``"-y"``: opposite to y).
    fields : tuple of 3 str
        The channels giving the sensor's x, y, z (default linear_acceleration.x/y/z).
    full_scale_m_s2 : float
        Range [m/s^2] used by the clipping check (nan: not declared).
    noise_density_m_s2_rt_hz : float
        Noise density [m/s^2/sqrt(Hz)] (nan: not declared).
    bits : int
        ADC resolution over +-full scale (0: not declared).
    sensitivity_tolerance : float
        1-sigma relative error of each channel's sensitivity (prior of the update's gains).
    mounting_tolerance_m : float
        1-sigma mounting position error per axis [m].
    delay_tolerance_s : float
        1-sigma DAQ delay of the sensor's stream relative to the forces [s].
    """

    name: str
    topic: str
    body: str
    position_m: tuple[float, float, float]
    axes: tuple[str, str, str]
    fields: tuple[str, ...] = DEFAULT_SENSOR_FIELDS
    full_scale_m_s2: float = float("nan")
    noise_density_m_s2_rt_hz: float = float("nan")
    bits: int = 0
    sensitivity_tolerance: float = DEFAULT_TOLERANCES["sensitivity_tolerance"]
    mounting_tolerance_m: float = DEFAULT_TOLERANCES["mounting_tolerance_m"]
    delay_tolerance_s: float = DEFAULT_TOLERANCES["delay_tolerance_s"]


@dataclass(frozen=True)
class Excitation:
    """A measured force: on a generalized coordinate (``dof``) or at a point of a body.

    Attributes
    ----------
    name, topic : str
    fields : tuple of str
        The channels holding the force [N].
    dof : str
        Coordinate the force acts on (e.g. ``"x2"``), "" for a point force.
    body : str
        Body of a point force ("" for a dof force).
    point_m : tuple of 3 float or ()
        Point of application in the hopper frame at rest [m] (() for a dof force).
    axes : tuple of str
        The hopper axis of each field (point forces; default from the field suffix).
    full_scale_n : float
        The force channel's range [N] (nan if not declared): a sample at it is clipped.
    """

    name: str
    topic: str
    fields: tuple[str, ...]
    dof: str = ""
    body: str = ""
    point_m: tuple[float, ...] = ()
    axes: tuple[str, ...] = ()
    full_scale_n: float = float("nan")


@dataclass(frozen=True)
class TestSetup:
    """A parsed test-setup file.

    Attributes
    ----------
    path : Path
    model : Path
        The rig's model file, resolved against the setup file's folder (or, when no file
        is there, against the working directory).
    sensors : tuple of Sensor
    excitations : tuple of Excitation
    """

    __test__ = False  # not a pytest test class

    path: Path
    model: Path
    sensors: tuple[Sensor, ...]
    excitations: tuple[Excitation, ...]

    @property
    def topics(self) -> tuple[str, ...]:
        """Every topic the setup names."""
        return tuple(s.topic for s in self.sensors) + tuple(e.topic for e in self.excitations)


def _fail(path: Path, where: str, why: str) -> SetupFileError:
    return SetupFileError(f"{path}: {where}: {why}")


def _axes(where: Where, axes: list[str], count: int) -> tuple[str, ...]:
    if len(axes) != count or len({a[-1] for a in axes}) != len(axes):
        raise where.fail(f"must be {count} distinct hopper axes from {AXES}, got {axes!r}")
    return tuple(axes)


def _distinct(where: Where, fields: Sequence[str]) -> None:
    """Each channel once: ``[x, x, z]`` would read one field as two axes."""
    twice = sorted({f for f in fields if fields.count(f) > 1})
    if twice:
        raise where.fail(f"names {twice[0]!r} twice in {list(fields)!r}: each axis its own field")


def _sensor(where: Where, t: dict[str, Any], tolerances: Mapping[str, float]) -> Sensor:
    fields = tuple(t.get("fields", DEFAULT_SENSOR_FIELDS))
    if len(fields) != 3:
        raise where.at("fields").fail(f"must name 3 channels (sensor x, y, z), got {list(fields)!r}")
    _distinct(where.at("fields"), fields)
    return Sensor(
        name=t["name"], topic=t["topic"], body=t["body"], position_m=tuple(t["position_m"]),  # type: ignore[arg-type]
        axes=_axes(where.at("axes"), t["axes"], 3), fields=fields,  # type: ignore[arg-type]
        full_scale_m_s2=t.get("full_scale_m_s2", float("nan")),
        noise_density_m_s2_rt_hz=t.get("noise_density_m_s2_rt_hz", float("nan")), bits=t.get("bits", 0),
        **{k: t.get(k, v) for k, v in tolerances.items()},
    )


def _excitation(where: Where, t: dict[str, Any]) -> Excitation:
    fields = tuple(t["fields"])
    if not fields:
        raise where.at("fields").fail("must name at least one channel")
    _distinct(where.at("fields"), fields)
    point = "point_m" in t or "body" in t
    if ("dof" in t) == point:
        raise where.fail("give either dof (a force on a coordinate) or body + point_m (a force at a point), not both" if point else "give dof, or body + point_m")
    if "dof" in t:
        if "axes" in t:
            raise where.at("axes").fail("only for point forces (body + point_m)")
        return Excitation(name=t["name"], topic=t["topic"], fields=fields, dof=t["dof"],
                          full_scale_n=t.get("full_scale_n", float("nan")))
    if "body" not in t or "point_m" not in t:
        raise where.fail("a point force needs both body and point_m")
    default = [f.rsplit(".", 1)[-1] for f in fields]
    axes = check(t.get("axes", default), ListOf(OneOf(AXES)), where.at("axes"))
    return Excitation(name=t["name"], topic=t["topic"], fields=fields, body=t["body"],
                      point_m=tuple(t["point_m"]), axes=_axes(where.at("axes"), axes, len(fields)),
                      full_scale_n=t.get("full_scale_n", float("nan")))


def _unique(path: Path, items: list[tuple[str, str]], what: str) -> None:
    seen: dict[str, str] = {}
    for where, value in items:
        if value in seen:
            raise _fail(path, where, f"duplicate {what} {value!r} (also in {seen[value]})")
        seen[value] = where


def parse_setup(raw: Mapping[str, Any], path: Path) -> TestSetup:
    """Validate a loaded TOML document (see :func:`load_setup`).

    Parameters
    ----------
    raw : mapping
        The document as ``tomllib`` returns it.
    path : Path
        The file it came from: named in errors; ``rig.model`` is resolved against its folder.
    """
    top = Where(path, SetupFileError)
    doc = check(raw, _SETUP, top)
    tolerances = {k: doc["rig"].get(k, v) for k, v in DEFAULT_TOLERANCES.items()}
    sensors = [_sensor(top.at("sensor").at(i), s, tolerances)
               for i, s in enumerate(doc.get("sensor", []))]
    excitations = [_excitation(top.at("excitation").at(i), e) for i, e in enumerate(doc.get("excitation", []))]
    named = [(f"sensor[{i}].name", s.name) for i, s in enumerate(sensors)] + [(f"excitation[{i}].name", e.name) for i, e in enumerate(excitations)]
    _unique(path, named, "name")
    _unique(path, [(w.replace(".name", ".topic"), x.topic) for (w, _), x in zip(named, [*sensors, *excitations])], "topic")
    return TestSetup(path=path, model=_model_path(path, doc["rig"]["model"]), sensors=tuple(sensors),
                     excitations=tuple(excitations))


def _model_path(path: Path, model: str) -> Path:
    """``rig.model`` against the setup file's folder; if no file is there but one is at
    the same path from the working directory (a setup written for the repository root),
    that one."""
    beside = (path.parent / model).resolve()
    from_cwd = Path(model).resolve()
    return from_cwd if not beside.exists() and from_cwd.exists() else beside


def load_setup(path: str | Path) -> TestSetup:
    """Read and validate a test-setup TOML file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    TestSetup

    Raises
    ------
    SetupFileError
        Invalid TOML, an unknown or missing key, a bad value; the message names the file
        and the key (e.g. ``sensor[1].axes``).
    """
    path = Path(path)
    return parse_setup(read_toml(path, SetupFileError), path)


def full_scales(setup: TestSetup) -> dict[str, dict[str, float]]:
    """Full scales for :func:`hopperid.ingest.read_log`'s clipping check.

    Parameters
    ----------
    setup : TestSetup

    Returns
    -------
    dict
        ``{topic: {field: full scale}}`` for the sensors [m/s^2] and the excitations [N]
        that declare one.
    """
    scales = {s.topic: {f: s.full_scale_m_s2 for f in s.fields} for s in setup.sensors
              if s.full_scale_m_s2 == s.full_scale_m_s2}
    return scales | {e.topic: dict.fromkeys(e.fields, e.full_scale_n) for e in setup.excitations
                     if e.full_scale_n == e.full_scale_n}


#: A sensor farther than this many times the model's own extent from its body's mass
#: centre is refused (a position in mm given as m, say).
POSITION_EXTENT_FACTOR = 3.0


def check_positions(setup: TestSetup, centre_m: Sequence[float], radius_m: float) -> None:
    """Refuse sensor positions far outside the model's geometry.

    Parameters
    ----------
    setup : TestSetup
    centre_m : sequence of 3 float
        The model's mass centre [m].
    radius_m : float
        The radius [m] around it that holds the model's geometry
        (:func:`hopperid.model.spec.model_extent_m`).

    Raises
    ------
    SetupFileError
        Naming ``sensor[i].position_m``, for a sensor farther than
        ``POSITION_EXTENT_FACTOR * radius_m`` from the centre; or ``sensor`` when there is
        none.
    """
    if not setup.sensors:
        raise _fail(setup.path, "sensor", "missing: a test needs at least one [[sensor]] table")
    points = [(f"sensor[{i}].position_m", s.position_m) for i, s in enumerate(setup.sensors)]
    points += [(f"excitation[{i}].point_m", e.point_m) for i, e in enumerate(setup.excitations)
               if e.body]
    for key, point in points:
        distance = math.dist(point, centre_m)
        if distance > POSITION_EXTENT_FACTOR * radius_m:
            raise _fail(setup.path, key,
                        f"{list(point)} is {distance:.3g} m from the model's mass "
                        f"centre, but the model's geometry lies within {radius_m:.3g} m of "
                        "it: a unit error (mm given as m)?")
