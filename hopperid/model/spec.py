"""The declarative model file: frozen dataclasses, TOML reading, validation and writing.

A model file describes the multibody system of the paper (Nukeshev et al., "Forced
vibrations of the hopper of fertilizer applying machine", Table 1): rigid bodies with their
joints, elastic-damping elements and excitation points. Every point is given in the
reference frame at rest, which coincides with the hopper's (body 1) frame. Body frames are
parallel to the reference frame at rest. See ``docs/model-file.md`` for the format.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from hopperid.errors import ModelFileError
from hopperid.tomlfile import ListOf, Number, OneOf, Table, Where, check, read_toml

AXES = ("x", "y", "z")
JOINTS = ("free", "prismatic", "fixed")
GROUND = "ground"
#: The components of an inertia tensor, diagonal first.
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")


@dataclass(frozen=True)
class Inertia:
    """Inertia of a rigid body about its mass centre, in body axes [kg m^2].

    Products follow the paper: ``xy = ∫ x y dm``; the tensor is
    ``[[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]]``.
    """

    xx: float
    yy: float
    zz: float
    xy: float = 0.0
    xz: float = 0.0
    yz: float = 0.0

    def tensor(self) -> np.ndarray:
        """Return the 3 x 3 inertia tensor [kg m^2]."""
        return np.array(
            [
                [self.xx, -self.xy, -self.xz],
                [-self.xy, self.yy, -self.yz],
                [-self.xz, -self.yz, self.zz],
            ]
        )


@dataclass(frozen=True)
class Body:
    """A rigid body and the joint that attaches it to its parent.

    Attributes
    ----------
    name : str
    mass_kg : float
    inertia_kg_m2 : Inertia
        About the mass centre, body axes [kg m^2].
    mass_centre_m : tuple of 3 float
        Mass centre in the reference frame at rest [m].
    joint : {"free", "prismatic", "fixed"}
        ``free``: 6 small motions (3 translations, 3 rotations) relative to the parent;
        ``prismatic``: a slide along ``axis`` of the parent; ``fixed``: none.
    parent : str
        ``"ground"`` or an earlier body.
    origin_m : tuple of 3 float
        The body frame's origin in the reference frame at rest [m].
    axis : str
        Slide axis of a prismatic joint, in the parent's axes ("x", "y" or "z").
    inertia_per_kg_m2 : Inertia or None
        The inertia per kilogram of mass [m^2] of a body whose inertia follows its mass (a
        fertilizer load: more of it, the same shape): ``inertia_kg_m2`` is then
        ``mass_kg * inertia_per_kg_m2``, kept so by :func:`body_with_mass`, and the
        parameter ``<body>.m`` moves both. ``None``: the inertia is fixed.
    """

    name: str
    mass_kg: float
    inertia_kg_m2: Inertia
    mass_centre_m: tuple[float, float, float]
    joint: str
    parent: str = GROUND
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: str = "x"
    inertia_per_kg_m2: Inertia | None = None


def scaled_inertia(inertia: Inertia, factor: float) -> Inertia:
    """Return ``factor`` times an inertia tensor (every component)."""
    return Inertia(**{k: factor * getattr(inertia, k) for k in INERTIA_KEYS})


def body_with_mass(body: Body, mass_kg: float) -> Body:
    """Return ``body`` with mass ``mass_kg`` [kg]; an inertia per kg follows the mass."""
    if body.inertia_per_kg_m2 is None:
        return replace(body, mass_kg=mass_kg)
    return replace(body, mass_kg=mass_kg,
                   inertia_kg_m2=scaled_inertia(body.inertia_per_kg_m2, mass_kg))


@dataclass(frozen=True)
class Element:
    """A linear elastic-damping element between ``body`` and ``other`` at one point.

    Its deformation is the relative displacement of the two bodies' material points that
    coincide with ``point_m`` at rest, along each axis in ``axes`` (reference axes).

    Attributes
    ----------
    name : str
        ``group`` or ``group.N`` (e.g. ``support.3``); parameters are addressed through it.
    body, other : str
        Body names; ``other`` may be ``"ground"``.
    point_m : tuple of 3 float
        Attachment point in the reference frame at rest [m].
    axes : tuple of str
        Axes the element acts along, a subset of ("x", "y", "z").
    stiffness_n_m, damping_n_s_m : tuple of float
        Per axis in ``axes`` [N/m], [N s/m].
    """

    name: str
    body: str
    other: str
    point_m: tuple[float, float, float]
    axes: tuple[str, ...]
    stiffness_n_m: tuple[float, ...]
    damping_n_s_m: tuple[float, ...]

    @property
    def group(self) -> str:
        """The element's group: its name without a trailing ``.N``."""
        head, _, tail = self.name.rpartition(".")
        return head if head and tail.isdigit() else self.name


@dataclass(frozen=True)
class Excitation:
    """A force along ``direction`` at ``point_m`` on ``body``, reacted on ``reaction_body``.

    With a reaction body (the electromagnet between hopper and rod) the force acts on the
    relative motion, giving the paper's generalized force on x2 (eq. 20).

    Attributes
    ----------
    amplitude_n : float
        Nominal amplitude [N] of the harmonic operating force.
    frequency_hz : float
        Nominal operating frequency [Hz].
    """

    name: str
    body: str
    point_m: tuple[float, float, float]
    direction: tuple[float, float, float]
    reaction_body: str = GROUND
    amplitude_n: float = 0.0
    frequency_hz: float = 0.0


@dataclass(frozen=True)
class Model:
    """A multibody model as read from a model file."""

    name: str
    bodies: tuple[Body, ...]
    elements: tuple[Element, ...]
    excitations: tuple[Excitation, ...] = ()
    gravity_m_s2: float = 9.81
    description: str = ""
    provenance: tuple[tuple[str, str], ...] = field(default=())
    source: str = ""

    def body(self, name: str) -> Body:
        """Return the body called ``name``."""
        for body in self.bodies:
            if body.name == name:
                return body
        raise ModelFileError(f"{self.source or self.name}: no body {name!r}; bodies: "
                             f"{', '.join(b.name for b in self.bodies)}")

    def excitation(self, name: str) -> Excitation:
        """Return the excitation called ``name``."""
        for exc in self.excitations:
            if exc.name == name:
                return exc
        raise ModelFileError(f"{self.source or self.name}: no excitation {name!r}; "
                             f"excitations: {', '.join(e.name for e in self.excitations)}")


# --------------------------------------------------------------------------- reading

_VECTOR = ListOf(float, 3)
_AXIS_VALUES = Table(dict.fromkeys(AXES, Number(at_least=0)))
_INERTIA = Table(dict.fromkeys(INERTIA_KEYS, float), required=("xx", "yy", "zz"))
_BODY = Table({"name": str, "mass_kg": float, "inertia_kg_m2": _INERTIA,
               "inertia_per_kg_m2": _INERTIA,
               "mass_centre_m": _VECTOR, "joint": OneOf(JOINTS), "parent": str,
               "origin_m": _VECTOR, "axis": OneOf(AXES)},
              required=("name", "mass_kg", "joint"))
_ELEMENT = Table({"name": str, "body": str, "other": str, "point_m": _VECTOR,
                  "stiffness_n_m": _AXIS_VALUES, "damping_n_s_m": _AXIS_VALUES},
                 required=("name", "body", "point_m", "stiffness_n_m"))
_EXCITATION = Table({"name": str, "body": str, "reaction_body": str, "point_m": _VECTOR,
                     "direction": _VECTOR, "amplitude_n": Number(at_least=0),
                     "frequency_hz": Number(at_least=0)},
                    required=("name", "body", "point_m", "direction"))
_FILE = Table({"model": Table({"name": str, "description": str,
                               "gravity_m_s2": Number(at_least=0)},
                              required=("name",)),
               "body": ListOf(_BODY), "element": ListOf(_ELEMENT),
               "excitation": ListOf(_EXCITATION), "provenance": Table(values=str)},
              required=("model", "body"))


def _name(raw: str, where: Where) -> str:
    if not raw.strip():
        raise where.fail(f"must be a non-empty string, got {raw!r}")
    return raw


def _read_inertia(values: dict[str, float], where: Where, unit: str = "kg m^2") -> Inertia:
    inertia = Inertia(**values)
    eigenvalues = np.linalg.eigvalsh(inertia.tensor())
    if eigenvalues.min() <= 0.0:
        raise where.fail(f"inertia tensor is not positive definite "
                         f"(eigenvalues {np.array2string(eigenvalues, precision=4)} {unit})")
    return inertia


def _read_body_inertia(table: dict[str, Any], mass: float,
                       where: Where) -> tuple[Inertia, Inertia | None]:
    """The inertia [kg m^2] and, for a load whose inertia follows its mass, per kg [m^2]."""
    given = [k for k in ("inertia_kg_m2", "inertia_per_kg_m2") if k in table]
    if len(given) != 1:
        raise where.fail("give exactly one of inertia_kg_m2 and inertia_per_kg_m2 (an "
                         "inertia per kg of mass, for a load whose inertia follows its mass)"
                         if given else "inertia_kg_m2: missing (required; or "
                         "inertia_per_kg_m2, an inertia per kg of mass)")
    if given[0] == "inertia_kg_m2":
        return _read_inertia(table["inertia_kg_m2"], where.at("inertia_kg_m2")), None
    per_kg = _read_inertia(table["inertia_per_kg_m2"], where.at("inertia_per_kg_m2"), "m^2")
    return scaled_inertia(per_kg, mass), per_kg


def _read_body(table: dict[str, Any], where: Where, known: list[str]) -> Body:
    name = _name(table["name"], where.at("name"))
    if name in known or name == GROUND:
        raise where.at("name").fail(f"duplicate body name {name!r}")
    parent = table.get("parent", GROUND)
    if parent != GROUND and parent not in known:
        raise where.at("parent").fail(
            f"parent {parent!r} is not an earlier body (known: {', '.join([GROUND, *known])})")
    mass = table["mass_kg"]
    if mass <= 0.0:
        raise where.at("mass_kg").fail(f"mass must be positive, got {mass!r}")
    origin = tuple(table.get("origin_m", (0.0, 0.0, 0.0)))
    inertia, per_kg = _read_body_inertia(table, mass, where)
    return Body(name=name, mass_kg=mass, inertia_kg_m2=inertia, inertia_per_kg_m2=per_kg,
                mass_centre_m=tuple(table.get("mass_centre_m", origin)),  # type: ignore[arg-type]
                joint=table["joint"], parent=parent, origin_m=origin,  # type: ignore[arg-type]
                axis=table.get("axis", "x"))


#: Largest stiffness [N/m] and damping [N s/m] accepted: beyond any element of a rig (a
#: steel bar 1 m^2 by 1 m is 2e11 N/m); a larger value is a typo, and would leave the
#: modal analysis without any precision.
MAX_STIFFNESS_N_M = 1e12
MAX_DAMPING_N_S_M = 1e9
#: Smallest body mass accepted, as a fraction of the heaviest body's [-].
MIN_MASS_RATIO = 1e-6


def _read_axis_values(values: dict[str, float], where: Where, maximum: float) -> dict[str, float]:
    if not values:
        raise where.fail("needs at least one of x, y, z")
    for axis, value in values.items():
        if value > maximum:
            raise where.at(axis).fail(f"{value:g} is beyond any physical element "
                                      f"(at most {maximum:g}): a typo?")
    return values


def _known_bodies(table: dict[str, Any], where: Where, keys: tuple[str, str],
                  bodies: list[str], what: str) -> None:
    """``keys[0]`` must name a body, ``keys[1]`` a body or the ground."""
    for key in keys:
        name = table.get(key, GROUND)
        if name not in bodies and not (key == keys[1] and name == GROUND):
            raise where.at(key).fail(f"{what}unknown body {name!r} (bodies: {', '.join(bodies)})")


def _read_element(table: dict[str, Any], where: Where, bodies: list[str]) -> Element:
    _known_bodies(table, where, ("body", "other"), bodies, "element attached to ")
    if table["body"] == table.get("other", GROUND):
        raise where.at("other").fail(f"the element joins body {table['body']!r} to itself "
                                     "(it would do nothing): name the other body or ground")
    stiffness = _read_axis_values(table["stiffness_n_m"], where.at("stiffness_n_m"),
                                  MAX_STIFFNESS_N_M)
    damping = _read_axis_values(table.get("damping_n_s_m", dict.fromkeys(stiffness, 0.0)),
                                where.at("damping_n_s_m"), MAX_DAMPING_N_S_M)
    if set(damping) - set(stiffness):
        extra = sorted(set(damping) - set(stiffness))[0]
        raise where.at("damping_n_s_m").fail(f"axis {extra!r} has damping but no stiffness")
    axes = tuple(a for a in AXES if a in stiffness)
    return Element(name=_name(table["name"], where.at("name")), body=table["body"],
                   other=table.get("other", GROUND),
                   point_m=tuple(table["point_m"]), axes=axes,  # type: ignore[arg-type]
                   stiffness_n_m=tuple(stiffness[a] for a in axes),
                   damping_n_s_m=tuple(damping.get(a, 0.0) for a in axes))


def _read_excitation(table: dict[str, Any], where: Where, bodies: list[str]) -> Excitation:
    _known_bodies(table, where, ("body", "reaction_body"), bodies, "")
    direction = np.array(table["direction"])
    if np.linalg.norm(direction) == 0.0:
        raise where.at("direction").fail("direction must not be zero")
    unit = tuple(float(v) for v in direction / np.linalg.norm(direction))
    return Excitation(name=_name(table["name"], where.at("name")), body=table["body"],
                      point_m=tuple(table["point_m"]),  # type: ignore[arg-type]
                      direction=(unit[0], unit[1], unit[2]),
                      reaction_body=table.get("reaction_body", GROUND),
                      amplitude_n=table.get("amplitude_n", 0.0),
                      frequency_hz=table.get("frequency_hz", 0.0))


def _unique(names: list[str], where: Where, what: str) -> None:
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            raise where.at(i).at("name").fail(f"duplicate {what} name {name!r}")
        seen.add(name)


def _check_masses(bodies: list[Body], where: Where) -> None:
    if not bodies:
        raise where.fail("needs at least one [[body]]")
    heaviest = max(b.mass_kg for b in bodies)
    for i, body in enumerate(bodies):
        if body.mass_kg < MIN_MASS_RATIO * heaviest:
            raise where.at(i).at("mass_kg").fail(
                f"{body.mass_kg:g} kg is less than {MIN_MASS_RATIO:g} of the heaviest body's "
                f"{heaviest:g} kg: the model would be numerically singular (a unit error?)")


#: An element or excitation point farther from the mass centre than this many times the
#: bodies' own size (their mass centres, origins, radii of gyration) is a unit error.
POINT_EXTENT_FACTOR = 10.0


def _check_points(bodies: list[Body], elements: list[Element], excitations: list[Excitation],
                  top: Where) -> None:
    """Refuse element and excitation points far outside the bodies (mm given as m: a
    support at 110 m gave modes at 7450 Hz and 6258 % damping)."""
    centre = _mass_centre(bodies)
    own = np.array([*(b.mass_centre_m for b in bodies), *(b.origin_m for b in bodies)])
    size = max(float(np.max(np.linalg.norm(own - centre, axis=1))), _gyration_radius(bodies))
    for kind, items in (("element", elements), ("excitation", excitations)):
        for i, item in enumerate(items):
            distance = float(np.linalg.norm(np.array(item.point_m) - centre))
            if distance > POINT_EXTENT_FACTOR * size:
                raise top.at(kind).at(i).at("point_m").fail(
                    f"{list(item.point_m)} is {distance:.3g} m from the mass centre, but the "
                    f"bodies lie within {size:.3g} m of it: a unit error (mm given as m)?")


def _check_body_points(bodies: list[Body], elements: list[Element], excitations: list[Excitation],
                       top: Where) -> None:
    """Refuse a body's mass centre or origin far from the points its elements and
    excitations act at (mm given as m: the rod's mass centre at 738 m was accepted)."""
    points = np.array([*(e.point_m for e in elements), *(e.point_m for e in excitations)]).reshape(-1, 3)
    if not len(points):
        return
    centre = points.mean(axis=0)
    size = max(float(np.max(np.linalg.norm(points - centre, axis=1))), _gyration_radius(bodies))
    for i, body in enumerate(bodies):
        for key in ("mass_centre_m", "origin_m"):
            distance = float(np.linalg.norm(np.array(getattr(body, key)) - centre))
            if distance > POINT_EXTENT_FACTOR * size:
                raise top.at("body").at(i).at(key).fail(
                    f"{list(getattr(body, key))} is {distance:.3g} m from the elements' points, but "
                    f"they lie within {size:.3g} m of their centre: a unit error (mm given as m)?")


def model_from_dict(raw: Mapping[str, Any], source: str = "<dict>") -> Model:
    """Build and validate a :class:`Model` from a parsed model-file mapping.

    Parameters
    ----------
    raw : mapping
        The parsed model file.
    source : str
        Its file name, for messages.

    Raises
    ------
    ModelFileError
        On any missing, unknown or invalid key; the message names ``source`` and the key.
    """
    top = Where(source, ModelFileError)
    doc = check(raw, _FILE, top)
    bodies: list[Body] = []
    for i, item in enumerate(doc["body"]):
        bodies.append(_read_body(item, top.at("body").at(i), [b.name for b in bodies]))
    _check_masses(bodies, top.at("body"))
    names = [b.name for b in bodies]
    elements = [_read_element(item, top.at("element").at(i), names)
                for i, item in enumerate(doc.get("element", []))]
    _unique([e.name for e in elements], top.at("element"), "element")
    excitations = [_read_excitation(item, top.at("excitation").at(i), names)
                   for i, item in enumerate(doc.get("excitation", []))]
    _unique([e.name for e in excitations], top.at("excitation"), "excitation")
    _check_body_points(bodies, elements, excitations, top)
    _check_points(bodies, elements, excitations, top)
    meta = doc["model"]
    return Model(name=_name(meta["name"], top.at("model").at("name")),
                 description=meta.get("description", ""),
                 gravity_m_s2=meta.get("gravity_m_s2", 9.81),
                 bodies=tuple(bodies), elements=tuple(elements), excitations=tuple(excitations),
                 provenance=tuple(doc.get("provenance", {}).items()), source=source)


def read_model(path: str | Path) -> Model:
    """Read and validate a model file (TOML).

    Parameters
    ----------
    path : str or Path
        The model file.

    Raises
    ------
    ModelFileError
        The file is not valid TOML or a key is missing, unknown or invalid; the message
        names the file and the key.
    FileNotFoundError
        The file does not exist.
    """
    path = Path(path)
    return model_from_dict(read_toml(path, ModelFileError), source=str(path))


def model_extent_m(model: Model) -> tuple[tuple[float, float, float], float]:
    """The model's size: its mass centre and the radius [m] that holds its geometry.

    The radius is the largest distance from the mass centre [m] of any point the model
    names (mass centres, origins, element and excitation points) plus the largest radius
    of gyration of a body; sensor positions are checked against it.
    """
    centre = _mass_centre(model.bodies)
    points = np.array([*(b.mass_centre_m for b in model.bodies),
                       *(b.origin_m for b in model.bodies),
                       *(e.point_m for e in model.elements),
                       *(e.point_m for e in model.excitations)])
    radius = (float(np.max(np.linalg.norm(points - centre, axis=1)))
              + _gyration_radius(model.bodies))
    return (float(centre[0]), float(centre[1]), float(centre[2])), radius


def _mass_centre(bodies) -> np.ndarray:
    """The bodies' common mass centre in the reference frame at rest [m], shape (3,)."""
    masses = np.array([b.mass_kg for b in bodies])
    return masses @ np.array([b.mass_centre_m for b in bodies]) / masses.sum()


def _gyration_radius(bodies) -> float:
    """The largest radius of gyration of a body [m]."""
    return max(math.sqrt(max(np.linalg.eigvalsh(b.inertia_kg_m2.tensor())) / b.mass_kg)
               for b in bodies)


# --------------------------------------------------------------------------- writing

def _inertia_dict(inertia: Inertia) -> dict[str, float]:
    return {k: getattr(inertia, k) for k in INERTIA_KEYS}


def _body_dict(body: Body) -> dict[str, Any]:
    inertia = ({"inertia_kg_m2": _inertia_dict(body.inertia_kg_m2)}
               if body.inertia_per_kg_m2 is None
               else {"inertia_per_kg_m2": _inertia_dict(body.inertia_per_kg_m2)})
    out: dict[str, Any] = {"name": body.name, "mass_kg": body.mass_kg, **inertia,
                           "mass_centre_m": list(body.mass_centre_m), "joint": body.joint,
                           "parent": body.parent, "origin_m": list(body.origin_m)}
    if body.joint == "prismatic":
        out["axis"] = body.axis
    return out


def _element_dict(element: Element) -> dict[str, Any]:
    return {"name": element.name, "body": element.body, "other": element.other,
            "point_m": list(element.point_m),
            "stiffness_n_m": dict(zip(element.axes, element.stiffness_n_m)),
            "damping_n_s_m": dict(zip(element.axes, element.damping_n_s_m))}


def _excitation_dict(exc: Excitation) -> dict[str, Any]:
    return {"name": exc.name, "body": exc.body, "reaction_body": exc.reaction_body,
            "point_m": list(exc.point_m), "direction": list(exc.direction),
            "amplitude_n": exc.amplitude_n, "frequency_hz": exc.frequency_hz}


def model_to_dict(model: Model) -> dict[str, Any]:
    """Return the model-file mapping of ``model`` (the inverse of :func:`model_from_dict`).

    Parameters
    ----------
    model : Model
        The model.
    """
    out: dict[str, Any] = {
        "model": {"name": model.name, "description": model.description,
                  "gravity_m_s2": model.gravity_m_s2},
        "body": [_body_dict(b) for b in model.bodies],
        "element": [_element_dict(e) for e in model.elements],
        "excitation": [_excitation_dict(e) for e in model.excitations],
    }
    if model.provenance:
        out["provenance"] = dict(model.provenance)
    return out


def write_model(model: Model, path: str | Path) -> Path:
    """Write ``model`` as a model file (TOML) that :func:`read_model` reads back identically.

    Parameters
    ----------
    model : Model
        The model.
    path : str or Path
        The model file to write.
    """
    path = Path(path)
    path.write_text(tomli_w.dumps(model_to_dict(model)), encoding="utf-8")
    return path


def with_provenance(model: Model, **entries: str) -> Model:
    """Return ``model`` with provenance entries added (e.g. logs, band, date of an update).

    Parameters
    ----------
    model : Model
        The model (not modified).
    **entries : str
        Provenance key -> text.
    """
    merged = dict(model.provenance)
    merged.update({k: str(v) for k, v in entries.items()})
    return replace(model, provenance=tuple(merged.items()))
