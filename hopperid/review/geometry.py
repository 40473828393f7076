"""The rig in 3D from the model file, at rest and animated per mode.

Drawn: each body as a box in its own frame (the hopper from its supports' plane up to its
sensors), the supports as springs from their attachment points down to the ground, the
rod on its joint (an arm from the hopper to the joint and the slide axis), the sensors with
their x/y/z axes (red/green/blue, as in the signal plots), the excitation points (magnet,
hammer; drawn on the hopper) and an axis triad. Colours are the same in every view and mode.

Per mode and label the tree is ``modes/mode_<k>/<label>/``: ``ghost/...`` the undeformed
rig (static, translucent), ``<body>`` a transform per frame with the body's drawing static
below it, ``supports`` the springs per frame. Frames are indexed on ``mode_phase`` and also
on ``time`` (one cycle over the first second), so the view is right on either timeline.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import Geometry, ShapeAnimation
from hopperid.review.paths import MODE_PHASE, TIME, mode_path, slug

BODY_COLOURS = ((110, 150, 215, 150), (225, 120, 40, 255), (160, 160, 160, 255))
GHOST_COLOUR = (150, 150, 150, 70)
SUPPORT_COLOUR, GROUND_COLOUR, ARM_COLOUR = (40, 40, 40), (90, 90, 90), (70, 70, 70)
AXIS_COLOURS = ((220, 40, 40), (30, 160, 60), (40, 90, 230))
EXCITATION_COLOUR = (200, 0, 160)
SUPPORT_DROP_M = 0.08
SENSOR_AXIS_M = 0.05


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


def _log_sensors(rec: rr.RecordingStream, geometry: Geometry, root: str, colour: tuple | None) -> None:
    for b, body in enumerate(geometry.body_names):
        on = [s for s, sb in enumerate(geometry.sensor_bodies) if sb == body]
        if not on:
            continue
        rot = geometry.rest_transforms[b, :3, :3]
        pos = local_points(geometry.rest_transforms[b], geometry.sensor_positions_m[on])
        rr.log(f"{root}/{slug(body)}/sensors", rr.Points3D(pos, labels=[geometry.sensor_names[s] for s in on],
                                                           colors=colour or (20, 20, 20), radii=0.008,
                                                           show_labels=colour is None), static=True, recording=rec)
        axes = np.concatenate([geometry.sensor_axes[s] @ rot for s in on]) * SENSOR_AXIS_M
        rr.log(f"{root}/{slug(body)}/sensor_axes", rr.Arrows3D(origins=np.repeat(pos, 3, axis=0), vectors=axes,
                                                               colors=[colour or c for _ in on for c in AXIS_COLOURS],
                                                               radii=0.0025), static=True, recording=rec)


def _log_extras(rec: rr.RecordingStream, geometry: Geometry, root: str, colour: tuple | None) -> None:
    """Arms of jointed bodies and the excitation points, fixed in body 0."""
    hopper = f"{root}/{slug(geometry.body_names[0])}"
    rest0 = geometry.rest_transforms[0]
    arms = [local_points(rest0, s) for b in range(1, len(geometry.body_names)) for s in arm_points(geometry, b)]
    if arms:
        rr.log(f"{hopper}/arms", rr.LineStrips3D(arms, colors=colour or ARM_COLOUR, radii=0.004), static=True,
               recording=rec)
    if geometry.excitation_names:
        pts = local_points(rest0, geometry.excitation_points_m)
        rr.log(f"{hopper}/excitations", rr.Points3D(pts, labels=geometry.excitation_names, radii=0.012,
                                                    colors=colour or EXCITATION_COLOUR, show_labels=colour is None),
               static=True, recording=rec)
        pushes = geometry.excitation_directions @ rest0[:3, :3] * 0.08
        rr.log(f"{hopper}/excitation_directions", rr.Arrows3D(origins=pts - pushes, vectors=pushes, radii=0.004,
                                                              colors=colour or EXCITATION_COLOUR),
               static=True, recording=rec)


def log_bodies(rec: rr.RecordingStream, geometry: Geometry, root: str, colour: tuple | None = None) -> None:
    """Static drawings in each body's frame (boxes, sensors, arms, excitations) and the
    ground points; ``colour`` draws all of it in one colour, unlabelled (the ghost)."""
    for b, name in enumerate(geometry.body_names):
        centre = local_points(geometry.rest_transforms[b], geometry.box_centre_m[b:b + 1])
        rr.log(f"{root}/{slug(name)}/box", rr.Boxes3D(centers=centre, half_sizes=geometry.box_half_size_m[b:b + 1],
                                                      colors=colour or BODY_COLOURS[min(b, 2)],
                                                      labels=None if colour else name, radii=0.002),
               static=True, recording=rec)
    _log_sensors(rec, geometry, root, colour)
    _log_extras(rec, geometry, root, colour)
    rr.log(f"{root}/ground", rr.Points3D(ground_points(geometry), colors=GROUND_COLOUR, radii=0.012), static=True,
           recording=rec)


def log_triad(rec: rr.RecordingStream, geometry: Geometry, root: str) -> None:
    """Reference axes x, y, z (red, green, blue) beside the rig's lowest corner."""
    corner = geometry.box_centre_m[0] - geometry.box_half_size_m[0] - (0.15, 0.0, SUPPORT_DROP_M)
    rr.log(f"{root}/axes", rr.Arrows3D(origins=np.repeat(corner[None], 3, 0), vectors=np.eye(3) * 0.1,
                                       colors=AXIS_COLOURS, labels=["x", "y", "z"], radii=0.004, show_labels=True),
           static=True, recording=rec)


def _log_rest_pose(rec: rr.RecordingStream, geometry: Geometry, root: str, colour: tuple | None = None) -> None:
    log_bodies(rec, geometry, root, colour)
    for b, name in enumerate(geometry.body_names):
        rest = geometry.rest_transforms[b]
        rr.log(f"{root}/{slug(name)}", rr.Transform3D(translation=rest[:3, 3], mat3x3=rest[:3, :3]),
               static=True, recording=rec)
    rr.log(f"{root}/supports", rr.LineStrips3D(np.stack([geometry.support_points_m, ground_points(geometry)], 1),
                                               colors=colour or SUPPORT_COLOUR, radii=0.004), static=True,
           recording=rec)


def log_rest(rec: rr.RecordingStream, geometry: Geometry, root: str = "geometry") -> None:
    """The rig at rest, all static, with the axis triad."""
    _log_rest_pose(rec, geometry, root)
    log_triad(rec, geometry, root)


def frame_index(frames: int) -> list[rr.TimeColumn]:
    """Frame ``k`` on ``mode_phase`` (k) and on ``time`` (k / frames s: a cycle per second)."""
    k = np.arange(frames)
    return [rr.TimeColumn(MODE_PHASE, sequence=k),
            rr.TimeColumn(TIME, duration=(k * (1e9 / frames)).astype("timedelta64[ns]"))]


def log_mode(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation, k: int) -> None:
    """Mode ``k`` of ``shapes``: the ghost, static drawings and one transform per body per frame."""
    root, frames = mode_path(k, shapes.label), shapes.frames
    _log_rest_pose(rec, geometry, f"{root}/ghost", GHOST_COLOUR)
    log_bodies(rec, geometry, root)
    log_triad(rec, geometry, root)
    index = frame_index(frames)
    for b, name in enumerate(geometry.body_names):
        t = shapes.transforms[k, :, b]
        rr.send_columns(f"{root}/{slug(name)}", indexes=index,
                        columns=rr.Transform3D.columns(translation=t[:, :3, 3], mat3x3=t[:, :3, :3]), recording=rec)
    top_local = local_points(geometry.rest_transforms[0], geometry.support_points_m)
    top = moved_points(shapes.transforms[k, :, 0], top_local)
    ground = np.broadcast_to(ground_points(geometry), top.shape)
    strips = np.stack([top, ground], axis=2).reshape(-1, 2, 3)
    n = len(geometry.support_names)
    rr.log(f"{root}/supports", rr.LineStrips3D.from_fields(colors=SUPPORT_COLOUR, radii=0.004), static=True,
           recording=rec)
    rr.send_columns(f"{root}/supports", indexes=index,
                    columns=rr.LineStrips3D.columns(strips=list(strips)).partition([n] * frames), recording=rec)


def log_shapes(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation) -> None:
    """Every mode of one shape set."""
    for k in range(shapes.frequency_hz.size):
        log_mode(rec, geometry, shapes, k)


def camera(geometry: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """A fixed eye position and look target [m] that hold the whole rig, seen from the front
    right and above."""
    corners = geometry.box_centre_m[:, None] + np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                                                         for sz in (-1, 1)]) * geometry.box_half_size_m[:, None]
    pts = np.vstack([corners.reshape(-1, 3), ground_points(geometry), geometry.sensor_positions_m])
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
    radius = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) / 2
    direction = np.array([0.55, -1.0, 0.55])
    return centre + direction / np.linalg.norm(direction) * radius * 2.6, centre
