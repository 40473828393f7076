"""Constructors of :mod:`hopperid.review.inputs` parts from ingest and model objects.

Pure functions: stage objects in, review dataclasses out. The pipeline (or the lead's
``review_result_dir``) composes them; nothing here calls rerun.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hopperid.ingest import Recording, Stream
from hopperid.ingest.checks import clipped_mask
from hopperid.model import Model, body_transforms, build_chain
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


def model_geometry(model: Model, sensor_names: Sequence[str] = (), sensor_positions_m: np.ndarray | None = None,
                   *, margin_m: float = 0.05, rod_half_size_m: Sequence[float] = (0.04, 0.006, 0.006)) -> Geometry:
    """Draw the model: body 0 a box around its supports and sensors, other bodies small boxes.

    Parameters
    ----------
    model : Model
    sensor_names, sensor_positions_m : sequence of str, ndarray (n, 3)
        Sensors on body 0 [m, reference frame at rest].
    margin_m : float
        Body 0's box extends this far beyond its outermost support points [m].
    rod_half_size_m : sequence of 3 float
        Half sizes of the box drawn for each other body, centred on its mass centre [m].
    """
    rest = build_chain(model).rest
    first = model.bodies[0].name
    supports = [e for e in model.elements if e.body == first and e.other == "ground"]
    pts = np.array([e.point_m for e in supports]).reshape(-1, 3)
    sensors = np.zeros((0, 3)) if sensor_positions_m is None else np.asarray(sensor_positions_m)
    outline = np.vstack([pts, sensors.reshape(-1, 3)])   # the box holds supports and sensors
    half0 = (np.abs(outline).max(axis=0) + (margin_m, margin_m, 0.0)) if len(outline) \
        else np.full(3, 0.2)
    centres = [np.asarray(model.bodies[0].mass_centre_m)] + [np.asarray(b.mass_centre_m) for b in model.bodies[1:]]
    halves = [half0] + [np.asarray(rod_half_size_m, float)] * (len(model.bodies) - 1)
    return Geometry(
        body_names=tuple(b.name for b in model.bodies), rest_transforms=rest, box_centre_m=np.array(centres),
        box_half_size_m=np.array(halves), support_points_m=pts, support_names=tuple(e.name for e in supports),
        sensor_positions_m=sensors,
        sensor_names=tuple(sensor_names))


def _corners(geometry: Geometry) -> list[np.ndarray]:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return [geometry.box_centre_m[b] + signs * geometry.box_half_size_m[b] for b in range(len(geometry.body_names))]


def _peak_displacement(model: Model, geometry: Geometry, q: np.ndarray) -> float:
    """Largest displacement [m] of any box corner for generalized displacement ``q``."""
    moved = body_transforms(model, q)
    worst = 0.0
    for b, pts in enumerate(_corners(geometry)):
        h = np.column_stack([pts, np.ones(len(pts))])
        local = np.linalg.solve(geometry.rest_transforms[b], h.T)
        worst = max(worst, float(np.abs((moved[b] @ local).T[:, :3] - pts).max()))
    return worst


def shape_animation(model: Model, geometry: Geometry, label: str, frequency_hz: np.ndarray, shapes: np.ndarray,
                    coordinates: Sequence[str], *, frames: int = 24, peak_m: float = 0.04) -> ShapeAnimation:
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
                          transforms=np.array(transforms), scale=np.array(scales))
