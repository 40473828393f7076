"""Constructors of :mod:`hopperid.review.inputs` parts from ingest and model objects.

Pure functions: stage objects in, review dataclasses out. The pipeline
(:mod:`hopperid.review.run_inputs`) and ``hopperid review LOGS``
(:func:`hopperid.review.cli.review_logs`) compose them; nothing here calls rerun.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.ingest import Recording, Stream
from hopperid.ingest.checks import clipped_mask
from hopperid.model import Model, body_transforms, build_chain
from hopperid.model.response import signed_axis
from hopperid.review.inputs import Geometry, ShapeAnimation, StreamTrace


def stream_trace(stream: Stream, log: str = "", origin_ns: int | None = None) -> StreamTrace:
    """A :class:`StreamTrace` of one ingest stream, clipped samples from its checks' full scale.

    Parameters
    ----------
    stream : Stream
    log : str
        Label of the log (default: the source file's stem).
    origin_ns : int, optional
        Stamp of ``time_s = 0`` [ns]; default the stream's first stamp.
    """
    origin = int(stream.stamp_ns[0]) if origin_ns is None and stream.samples else int(origin_ns or 0)
    clip = clipped_mask(np.asarray(stream.values), stream.checks.full_scale)
    gaps = stream.checks.gap_locations
    return StreamTrace(
        log=log or Path(stream.source).stem, topic=stream.topic, time_s=(stream.stamp_ns - origin) * 1e-9,
        channels=stream.channels, units=stream.units, values=stream.values,
        gap_index=[g.index for g in gaps], gap_missing=[g.missing for g in gaps],
        clipped_index=tuple(np.flatnonzero(row) for row in clip), time_origin_s=origin * 1e-9)


def recording_traces(recording: Recording, log: str = "") -> tuple[StreamTrace, ...]:
    """Every stream of ``recording``; time 0 at the recording's earliest stamp."""
    firsts = [int(s.stamp_ns[0]) for s in recording.streams if s.samples]
    origin = min(firsts) if firsts else 0
    label = log or (Path(recording.sources[0]).stem if recording.sources else "log")
    return tuple(stream_trace(s, label, origin) for s in recording.streams)


def _axis_vector(axis: str) -> np.ndarray:
    sign, k = signed_axis(axis)
    v = np.zeros(3)
    v[k] = sign
    return v


def hopper_box(model: Model, points_m: np.ndarray, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half size [m] of body 0's box: from its supports' plane (the bottom face)
    up to its highest sensor, ``margin_m`` beyond the outermost points in x and y."""
    pts = np.vstack([points_m.reshape(-1, 3), np.asarray(model.bodies[0].mass_centre_m)[None]])
    low, high = pts.min(axis=0) - (margin_m, margin_m, 0.0), pts.max(axis=0) + (margin_m, margin_m, 0.0)
    if high[2] - low[2] < margin_m:
        high[2] = low[2] + margin_m
    return (low + high) / 2, (high - low) / 2


def model_geometry(model: Model, sensor_names: Sequence[str] = (), sensor_positions_m: np.ndarray | None = None,
                   *, sensor_axes: Sequence[Sequence[str]] = (), sensor_bodies: Sequence[str] = (),
                   excitations: Sequence[tuple[str, Sequence[float], Sequence[float]]] = (),
                   margin_m: float = 0.03, rod_half_size_m: Sequence[float] = (0.06, 0.008, 0.008)) -> Geometry:
    """Draw the model file's rig: body 0 a box spanning its supports (bottom face) and the
    sensors on it (top), other bodies small boxes on their joints.

    Parameters
    ----------
    model : Model
    sensor_names, sensor_positions_m : sequence of str, ndarray (n, 3)
        Sensors [m, reference frame at rest].
    sensor_axes : sequence of 3 signed axis names per sensor
        The reference axis each sensor axis points along (the setup's ``axes``).
    sensor_bodies : sequence of str
        The body each sensor rides on (default body 0).
    excitations : sequence of (name, point_m, direction)
        Excitation points [m] and unit directions (``()`` when it has none). The model's
        own excitations (the magnet) are added when not named here.
    margin_m : float
        Body 0's box extends this far beyond its outermost supports and sensors in x, y [m].
    rod_half_size_m : sequence of 3 float
        Half sizes of the box drawn for each other body, centred on its mass centre [m].
    """
    rest = build_chain(model).rest
    first = model.bodies[0].name
    supports = [e for e in model.elements if e.body == first and e.other == "ground"]
    pts = np.array([e.point_m for e in supports]).reshape(-1, 3)
    sensors = np.zeros((0, 3)) if sensor_positions_m is None else np.asarray(sensor_positions_m).reshape(-1, 3)
    bodies = tuple(sensor_bodies) or (first,) * len(sensors)
    on_first = sensors[[b == first for b in bodies]] if len(sensors) else sensors
    centre0, half0 = hopper_box(model, np.vstack([pts, on_first]), margin_m)
    centres = [centre0] + [np.asarray(b.mass_centre_m) for b in model.bodies[1:]]
    halves = [half0] + [np.asarray(rod_half_size_m, float)] * (len(model.bodies) - 1)
    named = {name for name, _, _ in excitations}
    exc = list(excitations) + [(e.name, e.point_m, e.direction) for e in model.excitations if e.name not in named]
    axes = np.array([[_axis_vector(a) for a in ax] for ax in sensor_axes]).reshape(-1, 3, 3) if sensor_axes \
        else None
    return Geometry(
        body_names=tuple(b.name for b in model.bodies), rest_transforms=rest, box_centre_m=np.array(centres),
        box_half_size_m=np.array(halves), support_points_m=pts, support_names=tuple(e.name for e in supports),
        sensor_positions_m=sensors, sensor_names=tuple(sensor_names), sensor_axes=axes, sensor_bodies=bodies,
        excitation_names=tuple(e[0] for e in exc),
        excitation_points_m=np.array([e[1] for e in exc], float).reshape(-1, 3),
        excitation_directions=np.array([e[2] if len(e[2]) == 3 else (0.0, 0.0, 0.0) for e in exc],
                                       float).reshape(-1, 3),
        joint_points_m=np.array([b.origin_m for b in model.bodies], float),
        joint_axes=np.array([_axis_vector(b.axis) if b.joint == "prismatic" else np.zeros(3)
                             for b in model.bodies]))


def _peak_displacement(model: Model, geometry: Geometry, q: np.ndarray) -> float:
    """Largest displacement [m] of any box corner for generalized displacement ``q``."""
    moved = body_transforms(model, q)
    worst = 0.0
    for b, pts in enumerate(geometry.box_corners()):
        h = np.column_stack([pts, np.ones(len(pts))])
        local = np.linalg.solve(geometry.rest_transforms[b], h.T)
        worst = max(worst, float(np.abs((moved[b] @ local).T[:, :3] - pts).max()))
    return worst


def shape_animation(model: Model, geometry: Geometry, label: str, frequency_hz: np.ndarray, shapes: np.ndarray,
                    coordinates: Sequence[str], *, frames: int = 24, peak_m: float = 0.04,
                    damping_ratio: np.ndarray | None = None) -> ShapeAnimation:
    """Animate ``shapes[dof, mode]`` (real or complex, in the model's coordinates) over one cycle.

    Each shape is scaled so that its largest box-corner displacement is ``peak_m`` [m];
    frame ``k`` displaces the bodies by ``Re(scale * shape * exp(2 pi i k / frames))``
    through :func:`hopperid.model.body_transforms` (the paper's first-order rotations).
    """
    shapes = np.asarray(shapes, complex)
    phase = np.exp(2j * np.pi * np.arange(frames) / frames)
    transforms, scales = [], []
    for k in range(shapes.shape[1]):
        peak = max(_peak_displacement(model, geometry, np.real(shapes[:, k] * p)) for p in phase[: frames // 2 + 1])
        scale = peak_m / peak if peak > 0 else 1.0
        transforms.append([body_transforms(model, np.real(scale * shapes[:, k] * p)) for p in phase])
        scales.append(scale)
    return ShapeAnimation(label=label, coordinates=tuple(coordinates), frequency_hz=frequency_hz, shapes=shapes,
                          transforms=np.array(transforms), scale=np.array(scales), damping_ratio=damping_ratio,
                          peak_m=peak_m)
