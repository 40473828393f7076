"""The rig in 3D from the model file, at rest and animated per mode.

Drawn: each body as a box (the hopper from its supports' plane up to its sensors), the
supports as springs from their attachment points down to the ground, the rod on its joint
(an arm from the hopper to the joint and the slide axis), the sensors with their x/y/z axes
(red/green/blue, as in the signal plots), the excitation points (magnet, hammer; drawn on
the hopper) and an axis triad. Colours are the same in every view and mode.

``geometry/{boxes,lines,points,arrows}`` is the rig at rest; ``modes/rig/...`` the same
in translucent grey, the ghost every mode view includes. Every shape set (initial model,
measured) of a mode is drawn in the same place, the rig's own, and shown in a view of its
own with the same fixed camera (:func:`camera`), the views side by side: equal geometry
looks equal (two rigs side by side in one perspective view are seen from two directions,
so a box at rest looks sheared). Per mode and label, ``modes/mode_<k>/<label>/<body>``
holds a transform per frame with the body's drawing static in its own frame, and
``.../supports`` the springs per frame and the set's title above the rig. Frames are
indexed on ``mode_phase`` and also on ``time`` (one cycle over the first second), so the
views are right on either timeline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr

from hopperid.review.inputs import Geometry, ShapeAnimation
from hopperid.review.paths import MODE_PHASE, TIME, mode_path, slug

BODY_COLOURS = ((110, 150, 215, 150), (225, 120, 40, 255), (160, 160, 160, 255))
GHOST_COLOUR = (150, 150, 150, 70)
SUPPORT_COLOUR, ARM_COLOUR = (40, 40, 40), (70, 70, 70)
GROUND_COLOUR = (120, 72, 24)   # earth brown, used nowhere else: the fixed reference of every view
AXIS_COLOURS = ((220, 40, 40), (30, 160, 60), (40, 90, 230))
EXCITATION_COLOUR = (200, 0, 160)
SUPPORT_DROP_M = 0.08
SENSOR_AXIS_M = 0.05
#: The undeformed rig, drawn once and shown in every mode view.
GHOST_ROOT = "modes/rig"
#: Eye distance from the rig's centre, in rig radii.
EYE_DISTANCE = 2.8


def local_points(transform: np.ndarray, points_m: np.ndarray) -> np.ndarray:
    """Reference-frame points [m] expressed in the frame ``transform`` (4x4) maps from."""
    return (np.linalg.inv(transform) @ np.column_stack([points_m, np.ones(len(points_m))]).T).T[:, :3]


def moved_points(transforms: np.ndarray, local_m: np.ndarray) -> np.ndarray:
    """Points [m] fixed in a body, in the reference frame for each of ``transforms`` (f, 4, 4)."""
    return np.einsum("fab,pb->fpa", transforms[:, :3, :3], local_m) + transforms[:, None, :3, 3]


def ground_points(geometry: Geometry) -> np.ndarray:
    """The fixed (ground) ends of the supports [m]."""
    return geometry.support_points_m - (0.0, 0.0, SUPPORT_DROP_M)


def arm_points(geometry: Geometry, b: int) -> list[np.ndarray]:
    """Reference-frame strips joining body ``b``'s joint to body 0's box, and its slide axis."""
    joint = geometry.joint_points_m[b]
    centre, half = geometry.box_centre_m[0], geometry.box_half_size_m[0]
    face = np.clip(joint, centre - half, centre + half)
    strips = [np.array([face, joint])]
    if np.any(geometry.joint_axes[b]):
        reach = 1.5 * geometry.box_half_size_m[b] @ np.abs(geometry.joint_axes[b])
        strips.append(np.array([joint - reach * geometry.joint_axes[b], joint + reach * geometry.joint_axes[b]]))
    return strips


@dataclass(frozen=True)
class BodyParts:
    """What is drawn fixed in one body, in the body's frame [m]."""

    box_centre: np.ndarray
    box_half: np.ndarray
    points: np.ndarray
    point_labels: tuple[str, ...]
    point_colours: tuple[tuple[int, ...], ...]
    arrow_origins: np.ndarray
    arrows: np.ndarray
    arrow_colours: tuple[tuple[int, ...], ...]
    arms: tuple[np.ndarray, ...]


def body_parts(geometry: Geometry, b: int) -> BodyParts:
    """Box, sensors (points and x/y/z axes), and for body 0 the arms and excitation points."""
    rest = geometry.rest_transforms[b]
    rot = rest[:3, :3]
    on = [s for s, body in enumerate(geometry.sensor_bodies) if body == geometry.body_names[b]]
    pts = local_points(rest, geometry.sensor_positions_m[on])
    labels, colours = [geometry.sensor_names[s] for s in on], [(20, 20, 20)] * len(on)
    origins, arrows = np.repeat(pts, 3, axis=0), np.concatenate([geometry.sensor_axes[s] @ rot for s in on] +
                                                                 [np.zeros((0, 3))]) * SENSOR_AXIS_M
    arrow_colours = [c for _ in on for c in AXIS_COLOURS]
    arms: list[np.ndarray] = []
    if b == 0:
        arms = [local_points(rest, a) for j in range(1, len(geometry.body_names)) for a in arm_points(geometry, j)]
        exc = local_points(rest, geometry.excitation_points_m)
        push = geometry.excitation_directions @ rot * 0.08
        pts, origins, arrows = np.vstack([pts, exc]), np.vstack([origins, exc - push]), np.vstack([arrows, push])
        labels += list(geometry.excitation_names)
        colours += [EXCITATION_COLOUR] * len(exc)
        arrow_colours += [EXCITATION_COLOUR] * len(exc)
    centre = local_points(rest, geometry.box_centre_m[b:b + 1])[0]
    return BodyParts(centre, geometry.box_half_size_m[b], pts.reshape(-1, 3), tuple(labels), tuple(colours),
                     origins.reshape(-1, 3), arrows.reshape(-1, 3), tuple(arrow_colours), tuple(arms))


def _world(transform: np.ndarray, local: np.ndarray) -> np.ndarray:
    return local.reshape(-1, 3) @ transform[:3, :3].T + transform[:3, 3]


def log_world(rec: rr.RecordingStream, geometry: Geometry, root: str, colour: tuple | None = None) -> None:
    """The rig at rest in the reference frame, static, as four entities (boxes, lines,
    points, arrows with the axis triad); ``colour`` draws it all in one colour, unlabelled."""
    parts = [body_parts(geometry, b) for b in range(len(geometry.body_names))]
    rest = geometry.rest_transforms
    rr.log(f"{root}/boxes", rr.Boxes3D(centers=[_world(rest[b], p.box_centre) for b, p in enumerate(parts)],
                                       half_sizes=[p.box_half for p in parts], radii=0.002,
                                       colors=colour or [BODY_COLOURS[min(b, 2)] for b in range(len(parts))],
                                       labels=None if colour else list(geometry.body_names)),
           static=True, recording=rec)
    springs = list(np.stack([geometry.support_points_m, ground_points(geometry)], 1))
    arms = [_world(rest[0], a) for a in parts[0].arms]
    rr.log(f"{root}/lines", rr.LineStrips3D(springs + arms, radii=0.004,
                                            colors=colour or [SUPPORT_COLOUR] * len(springs) + [ARM_COLOUR] * len(arms)),
           static=True, recording=rec)
    pts = [_world(rest[b], p.points) for b, p in enumerate(parts)] + [ground_points(geometry)]
    labels = [t for p in parts for t in p.point_labels] + [""] * len(geometry.support_names)
    colours = [colour or c for p in parts for c in p.point_colours] + [GROUND_COLOUR] * len(geometry.support_names)
    radii = [0.009] * (len(labels) - len(geometry.support_names)) + [0.014] * len(geometry.support_names)
    rr.log(f"{root}/points", rr.Points3D(np.vstack(pts), radii=radii, colors=colours,
                                         labels=None if colour else labels), static=True, recording=rec)
    shown = parts if colour is None else []   # the ghost has the triad only
    corner = geometry.box_centre_m[0] - geometry.box_half_size_m[0] - (0.15, 0.0, SUPPORT_DROP_M)
    origins = [_world(rest[b], p.arrow_origins) for b, p in enumerate(shown)] + [np.repeat(corner[None], 3, 0)]
    vectors = [p.arrows @ rest[b, :3, :3].T for b, p in enumerate(shown)] + [np.eye(3) * 0.1]
    rr.log(f"{root}/arrows", rr.Arrows3D(origins=np.vstack(origins), vectors=np.vstack(vectors), radii=0.0025,
                                         colors=[c for p in shown for c in p.arrow_colours] + list(AXIS_COLOURS),
                                         labels=[""] * sum(len(p.arrows) for p in shown) + ["x", "y", "z"],
                                         show_labels=True), static=True, recording=rec)


def log_body(rec: rr.RecordingStream, geometry: Geometry, root: str, b: int) -> None:
    """Body ``b`` drawn in its own frame on ``root/<body>`` (the caller logs its transform):
    box, sensors and excitation points, their axes, the arms, all in one static row."""
    parts, path = body_parts(geometry, b), f"{root}/{slug(geometry.body_names[b])}"
    drawing: list = [rr.Boxes3D(centers=[parts.box_centre], half_sizes=[parts.box_half], radii=0.002,
                                colors=BODY_COLOURS[min(b, 2)])]
    if len(parts.points):
        drawing += [rr.Points3D(parts.points, radii=0.009, colors=parts.point_colours),
                    rr.Arrows3D(origins=parts.arrow_origins, vectors=parts.arrows, radii=0.0025,
                                colors=parts.arrow_colours)]
    if parts.arms:
        drawing.append(rr.LineStrips3D(parts.arms, colors=ARM_COLOUR, radii=0.004))
    rr.log(path, *drawing, static=True, recording=rec)


def extent(geometry: Geometry) -> tuple[np.ndarray, float]:
    """Centre and radius [m] of a sphere around the rig (boxes, ground points, sensors)."""
    pts = np.vstack([geometry.box_corners().reshape(-1, 3), ground_points(geometry), geometry.sensor_positions_m])
    return (pts.min(axis=0) + pts.max(axis=0)) / 2, float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) / 2


def log_rest(rec: rr.RecordingStream, geometry: Geometry, root: str = "geometry") -> None:
    """The rig at rest (static) and its ghost under ``modes/rig``, which every mode view shows."""
    log_world(rec, geometry, root)
    log_world(rec, geometry, GHOST_ROOT, GHOST_COLOUR)


def frame_index(frames: int) -> list[rr.TimeColumn]:
    """Frame ``k`` on ``mode_phase`` (k) and on ``time`` (k / frames s: a cycle per second)."""
    k = np.arange(frames)
    return [rr.TimeColumn(MODE_PHASE, sequence=k),
            rr.TimeColumn(TIME, duration=(k * (1e9 / frames)).astype("timedelta64[ns]"))]


def log_mode(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation, k: int, title: str = "") -> None:
    """Mode ``k`` of ``shapes``, in the rig's place: each body's drawing and its transform
    per frame, the springs, ``title`` above the rig."""
    root, frames = mode_path(k, shapes.label), shapes.frames
    index = frame_index(frames)
    for b, name in enumerate(geometry.body_names):
        log_body(rec, geometry, root, b)
        t = shapes.transforms[k, :, b]
        rr.send_columns(f"{root}/{slug(name)}", indexes=index,
                        columns=rr.Transform3D.columns(translation=t[:, :3, 3], mat3x3=t[:, :3, :3]), recording=rec)
    top_local = local_points(geometry.rest_transforms[0], geometry.support_points_m)
    top = moved_points(shapes.transforms[k, :, 0], top_local)
    ground = np.broadcast_to(ground_points(geometry), top.shape)
    strips = np.stack([top, ground], axis=2).reshape(-1, 2, 3)
    n = len(geometry.support_names)
    centre, radius = extent(geometry)
    rr.log(f"{root}/supports", rr.LineStrips3D.from_fields(colors=SUPPORT_COLOUR, radii=0.004),
           rr.Points3D([centre + (0.0, 0.0, 0.9 * radius)], radii=0.001, colors=(20, 20, 20),
                       labels=[title or shapes.label], show_labels=True), static=True, recording=rec)
    rr.send_columns(f"{root}/supports", indexes=index,
                    columns=rr.LineStrips3D.columns(strips=list(strips)).partition([n] * frames), recording=rec)


def log_shapes(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation,
               titles: tuple[str, ...] = ()) -> None:
    """Every mode of one shape set, titled ``titles[k]``."""
    for k in range(shapes.frequency_hz.size):
        log_mode(rec, geometry, shapes, k, titles[k] if k < len(titles) else "")


def camera(geometry: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """A fixed eye position and look target [m] that hold the whole rig, seen from the front
    right and above (far enough for a view of half the window's width)."""
    centre, radius = extent(geometry)
    direction = np.array([0.55, -1.0, 0.55])
    return centre + direction / np.linalg.norm(direction) * radius * EYE_DISTANCE, centre
