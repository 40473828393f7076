"""The rig in 3D: bodies as boxes, supports, sensors, and every mode shape animated on the
``mode_phase`` timeline, model and measured shapes in side-by-side views.

Per mode and label the tree is ``modes/mode_<k>/<label>/<body>`` (a transform per frame,
the body's box static in its own frame), ``.../<label>/supports`` (spring lines, world
coordinates per frame) and ``.../<label>/ground`` (the fixed support ends).
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from hopperid.review.inputs import Geometry, ShapeAnimation
from hopperid.review.paths import MODE_PHASE, mode_path, slug

BODY_COLOURS = ((120, 160, 220, 160), (220, 120, 40, 255), (160, 160, 160, 255))
SUPPORT_DROP_M = 0.08


def local_points(transform: np.ndarray, points_m: np.ndarray) -> np.ndarray:
    """Reference-frame points [m] expressed in the frame ``transform`` (4x4) maps from."""
    return (np.linalg.inv(transform) @ np.column_stack([points_m, np.ones(len(points_m))]).T).T[:, :3]


def moved_points(transforms: np.ndarray, local_m: np.ndarray) -> np.ndarray:
    """Points [m] fixed in a body, in the reference frame for each of ``transforms`` (f, 4, 4)."""
    return np.einsum("fab,pb->fpa", transforms[:, :3, :3], local_m) + transforms[:, None, :3, 3]


def log_bodies(rec: rr.RecordingStream, geometry: Geometry, root: str) -> None:
    """Static boxes (in each body's frame), the sensors on body 0 and the support ends."""
    for b, name in enumerate(geometry.body_names):
        centre = local_points(geometry.rest_transforms[b], geometry.box_centre_m[b:b + 1])
        rr.log(f"{root}/{slug(name)}/box", rr.Boxes3D(centers=centre, half_sizes=geometry.box_half_size_m[b:b + 1],
                                                      colors=BODY_COLOURS[min(b, 2)], labels=name),
               static=True, recording=rec)
    if geometry.sensor_names:
        sensors = local_points(geometry.rest_transforms[0], geometry.sensor_positions_m)
        rr.log(f"{root}/{slug(geometry.body_names[0])}/sensors",
               rr.Points3D(sensors, labels=geometry.sensor_names, colors=(20, 20, 20), radii=0.012),
               static=True, recording=rec)
    ground = geometry.support_points_m - (0.0, 0.0, SUPPORT_DROP_M)
    rr.log(f"{root}/ground", rr.Points3D(ground, labels=geometry.support_names, colors=(90, 90, 90), radii=0.01),
           static=True, recording=rec)


def log_rest(rec: rr.RecordingStream, geometry: Geometry, root: str = "geometry") -> None:
    """The rig at rest: bodies (each box in its body's frame, placed by its rest
    transform), sensors, supports (all static)."""
    log_bodies(rec, geometry, root)
    for b, name in enumerate(geometry.body_names):
        rest = geometry.rest_transforms[b]
        rr.log(f"{root}/{slug(name)}", rr.Transform3D(translation=rest[:3, 3], mat3x3=rest[:3, :3]),
               static=True, recording=rec)
    ground = geometry.support_points_m - (0.0, 0.0, SUPPORT_DROP_M)
    rr.log(f"{root}/supports", rr.LineStrips3D(np.stack([geometry.support_points_m, ground], 1),
                                               colors=(60, 60, 60), radii=0.004), static=True, recording=rec)


def log_mode(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation, k: int) -> None:
    """Mode ``k`` of ``shapes``: static geometry and one transform per body per frame."""
    root, frames = mode_path(k, shapes.label), shapes.frames
    log_bodies(rec, geometry, root)
    index = [rr.TimeColumn(MODE_PHASE, sequence=np.arange(frames))]
    for b, name in enumerate(geometry.body_names):
        t = shapes.transforms[k, :, b]
        rr.send_columns(f"{root}/{slug(name)}", indexes=index,
                        columns=rr.Transform3D.columns(translation=t[:, :3, 3], mat3x3=t[:, :3, :3]), recording=rec)
    top_local = local_points(geometry.rest_transforms[0], geometry.support_points_m)
    top = moved_points(shapes.transforms[k, :, 0], top_local)
    ground = np.broadcast_to(geometry.support_points_m - (0.0, 0.0, SUPPORT_DROP_M), top.shape)
    strips = np.stack([top, ground], axis=2).reshape(-1, 2, 3)
    n = len(geometry.support_names)
    rr.send_columns(f"{root}/supports", indexes=index,
                    columns=rr.LineStrips3D.columns(strips=list(strips)).partition([n] * frames), recording=rec)


def log_shapes(rec: rr.RecordingStream, geometry: Geometry, shapes: ShapeAnimation) -> None:
    """Every mode of one shape set."""
    for k in range(shapes.frequency_hz.size):
        log_mode(rec, geometry, shapes, k)
