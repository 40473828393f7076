"""Model parameters addressed by name, for updating and studies.

Names
-----
- ``<group>.c_<axis>`` / ``<group>.b_<axis>``: stiffness [N/m] / damping [N s/m] along
  ``axis`` of every element of a group (``support.c_x`` sets all four supports);
- ``<group>.<N>.c_<axis>``: one element of a group (``support.3.c_z``);
- ``<group>.c`` / ``<group>.b``: the same for a group whose elements act along one axis
  (``rod.c``, ``rod.b``);
- ``<body>.m`` [kg] and ``<body>.J_xx``, ``J_yy``, ``J_zz``, ``J_xy``, ``J_xz``, ``J_yz``
  [kg m^2] (products as in the paper). The mass of a body with an inertia per kg (a
  fertilizer load, ``inertia_per_kg_m2``) moves its inertia with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

from hopperid.errors import ParameterError
from hopperid.model.spec import AXES, Element, Inertia, Model, body_with_mass, scaled_inertia

_BODY_ATTRS = {"m": "mass_kg", "J_xx": "xx", "J_yy": "yy", "J_zz": "zz", "J_xy": "xy",
               "J_xz": "xz", "J_yz": "yz"}
_ELEMENT_KINDS = {"c": "stiffness_n_m", "b": "damping_n_s_m"}


@dataclass(frozen=True)
class Target:
    """One number in a model that a parameter name addresses.

    ``kind`` is ``"body"`` (``index`` into bodies, ``attr`` a key of the body attributes) or
    ``"element"`` (``index`` into elements, ``attr`` "c" or "b", ``axis`` the axis index in
    the element's ``axes``).
    """

    kind: str
    index: int
    attr: str
    axis: int = 0


def _groups(model: Model) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for i, element in enumerate(model.elements):
        groups.setdefault(element.group, []).append(i)
    return groups


def _element_targets(model: Model, indices: list[int], kind: str, axis: str | None,
                     name: str) -> tuple[Target, ...]:
    targets = []
    for i in indices:
        element = model.elements[i]
        if axis is None:
            if len(element.axes) != 1:
                raise ParameterError(f"parameter {name!r}: element {element.name!r} acts along "
                                     f"{', '.join(element.axes)}; name the axis, e.g. "
                                     f"{name}_{element.axes[0]}")
            targets.append(Target("element", i, kind, 0))
        elif axis in element.axes:
            targets.append(Target("element", i, kind, element.axes.index(axis)))
    return tuple(targets)


def _resolve_element(model: Model, head: str, attr: str, name: str) -> tuple[Target, ...]:
    kind, _, axis = attr.partition("_")
    if kind not in _ELEMENT_KINDS or (axis and axis not in AXES):
        return ()
    groups = _groups(model)
    if head in groups:
        indices = groups[head]
    else:
        indices = [i for i, e in enumerate(model.elements) if e.name == head]
    return _element_targets(model, indices, kind, axis or None, name)


def resolve(model: Model, name: str) -> tuple[Target, ...]:
    """Return the model numbers that parameter ``name`` addresses.

    Raises
    ------
    ParameterError
        ``name`` addresses nothing; the message lists the valid names.
    """
    head, _, attr = name.rpartition(".")
    targets: tuple[Target, ...] = ()
    if attr in _BODY_ATTRS:
        targets = tuple(Target("body", i, attr) for i, b in enumerate(model.bodies)
                        if b.name == head)
    elif head:
        targets = _resolve_element(model, head, attr, name)
    if not targets:
        raise ParameterError(f"unknown parameter {name!r} for model {model.name!r}; valid "
                             f"names: {', '.join(parameter_names(model))}")
    return targets


def parameter_names(model: Model) -> tuple[str, ...]:
    """Return every valid parameter name of ``model``, group names first.

    Parameters
    ----------
    model : Model
        The model.
    """
    names: list[str] = []
    for group, indices in _groups(model).items():
        first: Element = model.elements[indices[0]]
        axes = first.axes
        single = all(model.elements[i].axes == axes for i in indices) and len(axes) == 1
        for kind in _ELEMENT_KINDS:
            names += [f"{group}.{kind}"] if single else [f"{group}.{kind}_{a}" for a in axes]
        if len(indices) > 1:
            for i in indices:
                element = model.elements[i]
                names += [f"{element.name}.{k}_{a}" for k in _ELEMENT_KINDS for a in element.axes]
    for body in model.bodies:
        names += [f"{body.name}.{attr}" for attr in _BODY_ATTRS]
    return tuple(names)


def _value(model: Model, target: Target) -> float:
    if target.kind == "body":
        body = model.bodies[target.index]
        if target.attr == "m":
            return body.mass_kg
        return float(getattr(body.inertia_kg_m2, _BODY_ATTRS[target.attr]))
    element = model.elements[target.index]
    return getattr(element, _ELEMENT_KINDS[target.attr])[target.axis]


def get_parameter(model: Model, name: str) -> float:
    """Return the value of parameter ``name`` (SI units, see the module docstring).

    Parameters
    ----------
    model : Model
        The model.
    name : str
        A parameter name (:func:`parameter_names`).

    Raises
    ------
    ParameterError
        Unknown name, or a group parameter whose elements hold different values.
    """
    values = {_value(model, t) for t in resolve(model, name)}
    if len(values) > 1:
        raise ParameterError(f"parameter {name!r} differs across its elements "
                             f"({', '.join(f'{v:g}' for v in sorted(values))}); "
                             "address one element, e.g. support.1.c_x")
    return values.pop()


def _set_body(model: Model, target: Target, value: float) -> Model:
    body = model.bodies[target.index]
    if target.attr == "m":
        body = body_with_mass(body, value)
    else:
        inertia: Inertia = replace(body.inertia_kg_m2, **{_BODY_ATTRS[target.attr]: value})
        per_kg = (None if body.inertia_per_kg_m2 is None
                  else scaled_inertia(inertia, 1.0 / body.mass_kg))
        body = replace(body, inertia_kg_m2=inertia, inertia_per_kg_m2=per_kg)
    bodies = list(model.bodies)
    bodies[target.index] = body
    return replace(model, bodies=tuple(bodies))


def _set_element(model: Model, target: Target, value: float) -> Model:
    element = model.elements[target.index]
    field_name = _ELEMENT_KINDS[target.attr]
    values = list(getattr(element, field_name))
    values[target.axis] = value
    elements = list(model.elements)
    elements[target.index] = replace(element, **{field_name: tuple(values)})
    return replace(model, elements=tuple(elements))


def set_parameters(model: Model, values: Mapping[str, float]) -> Model:
    """Return a new model with the named parameters set.

    Parameters
    ----------
    model : Model
        The model (not modified).
    values : mapping of str to float
        Parameter name -> value [SI].

    Raises
    ------
    ParameterError
        An unknown name, or a mass, stiffness or damping that is negative.
    """
    for name, value in values.items():
        value = float(value)
        if value < 0.0 and not name.rsplit(".", 1)[-1] in ("J_xy", "J_xz", "J_yz"):
            raise ParameterError(f"parameter {name!r} must be >= 0, got {value:g}")
        for target in resolve(model, name):
            setter = _set_body if target.kind == "body" else _set_element
            model = setter(model, target, value)
    return model
