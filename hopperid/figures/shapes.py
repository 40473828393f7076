"""Mode shapes as wireframes of the hopper and the rod (matplotlib Agg, no pyplot), each
view the orthographic projection (:func:`project`) of the 3D rig, all views on one plain 2D
axes (axis off, one scale).

The hopper is drawn as the box around its supports (and sensors), the rod as the segment
from the magnet's point to its mass centre, the supports as posts to the ground. A mode
moves the bodies by the model's first-order kinematics (:func:`hopperid.model.body_transforms`)
under the shape scaled to a visible displacement; the undeformed rig is drawn grey beneath.
Each mode gets two views side by side: the model's shape and the measured one, with their MAC.
A light ground-plane grid and an x/y/z triad show the views' orientation (one for all).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from hopperid.model import Model, body_transforms, build_chain
from hopperid.figures.plots import save

__all__ = ["plot_shapes", "project"]

#: Largest displacement of a drawn point [m] under a scaled shape.
PEAK_M = 0.15
#: Grid lines each way across the ground plane of a mode view (the ends included).
GRID_LINES = 5
#: Gaps between the views' cells, across and down (the titles' room), as fractions of a cell.
VIEW_GAP = (0.04, 0.12)
#: The views' elevation and azimuth [deg] (matplotlib's 3D view angles).
ELEV_DEG, AZIM_DEG = 22.0, -58.0
#: Box edges as corner index pairs (corners ordered by the sign bits of x, y, z).
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


@dataclass(frozen=True)
class Wireframe:
    """Points of the rig at rest [m, reference frame] and the lines between them.

    ``points`` rows belong to ``body`` (index into the model's bodies); ``lines`` pairs
    point indices; ``ground`` are the support ends (fixed).
    """

    points: np.ndarray
    body: np.ndarray
    lines: tuple[tuple[int, int], ...]
    ground: np.ndarray
    supports: np.ndarray


def wireframe(model: Model, sensor_positions_m: np.ndarray | None = None) -> Wireframe:
    """The hopper's box (around supports and sensors), the rod's segment and the supports."""
    first = model.bodies[0].name
    feet = np.array([e.point_m for e in model.elements if e.body == first
                     and e.other == "ground"], float).reshape(-1, 3)
    outline = feet if sensor_positions_m is None else np.vstack([feet, sensor_positions_m])
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    signs = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], float)
    box = lo + signs * (hi - lo)
    points, body, lines = [box], [np.zeros(8, int)], list(_EDGES)
    for b, spec in enumerate(model.bodies[1:], start=1):
        ends = [np.asarray(spec.mass_centre_m, float)]
        ends += [np.asarray(e.point_m, float) for e in model.excitations if e.body == spec.name]
        if len(ends) == 1:
            ends.append(ends[0] - (0.08, 0.0, 0.0))
        start = sum(len(p) for p in points)
        points.append(np.array(ends[:2]))
        body.append(np.full(2, b))
        lines.append((start, start + 1))
    points = np.vstack(points)
    start = len(points)
    supports = np.arange(start, start + len(feet))
    points = np.vstack([points, feet])
    body.append(np.zeros(len(feet), int))
    ground = feet - (0.0, 0.0, 0.08)
    return Wireframe(points, np.concatenate(body), tuple(lines), ground, supports)


def moved(model: Model, frame: Wireframe, q: np.ndarray) -> np.ndarray:
    """The wireframe's points [m] with the bodies displaced by generalized ``q``."""
    rest = build_chain(model).rest
    now = body_transforms(model, q)
    h = np.column_stack([frame.points, np.ones(len(frame.points))])
    out = np.empty_like(frame.points)
    for b in range(len(model.bodies)):
        rows = frame.body == b
        local = np.linalg.solve(rest[b], h[rows].T)
        out[rows] = (now[b] @ local).T[:, :3]
    return out


def scaled(model: Model, frame: Wireframe, shape: np.ndarray) -> np.ndarray:
    """``shape`` scaled so that its largest point displacement is :data:`PEAK_M`."""
    shape = np.nan_to_num(np.real(np.asarray(shape, float)))
    if not np.any(shape):
        return shape
    probe = 1e-4 / np.max(np.abs(shape))
    peak = np.max(np.linalg.norm(moved(model, frame, probe * shape) - frame.points, axis=1))
    return shape * (probe * PEAK_M / peak if peak > 0 else 1.0)


def project(points: np.ndarray, elev_deg: float, azim_deg: float) -> np.ndarray:
    """Orthographic projection of points on the screen of a camera at an elevation and
    azimuth (matplotlib's 3D view angles).

    The screen's right is the horizontal ``(-sin a, cos a, 0)``, its up
    ``(-sin e cos a, -sin e sin a, cos e)``: both orthogonal to the direction to the camera
    ``(cos e cos a, cos e sin a, sin e)``.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Points [m] in the reference frame.
    elev_deg : float
        The camera's elevation above the x-y plane [deg].
    azim_deg : float
        The camera's azimuth about z, from x [deg].

    Returns
    -------
    ndarray, shape (n, 2)
        Screen coordinates [m], right and up, at the scale of the points.
    """
    e, a = np.radians(elev_deg), np.radians(azim_deg)
    right = (-np.sin(a), np.cos(a), 0.0)
    up = (-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e))
    return np.asarray(points, float) @ np.column_stack([right, up])


def _segments(starts: np.ndarray, stops: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Segments as one projected polyline broken by NaN rows (one artist draws them all),
    (2, 3 n) screen coordinates [m] shifted by the view's place ``at`` [m] (2,)."""
    gap = np.full_like(starts, np.nan)
    path = np.stack([starts, stops, gap], axis=1).reshape(-1, 3)
    return (project(path, ELEV_DEG, AZIM_DEG) + at).T


def _draw_rig(ax, frame: Wireframe, points: np.ndarray, at: np.ndarray, color: str,
              width: float) -> None:
    """Box edges, the rod (thick) and the supports to the ground, of ``points``."""
    lines = np.array(frame.lines)
    box, rod = lines[: len(_EDGES)], lines[len(_EDGES):]
    ax.plot(*_segments(points[box[:, 0]], points[box[:, 1]], at), color=color, lw=width)
    if len(rod):
        ax.plot(*_segments(points[rod[:, 0]], points[rod[:, 1]], at), color=color,
                lw=2.2 * width)
    ax.plot(*_segments(points[frame.supports], frame.ground, at), color=color, lw=0.5 * width)


def _view_box(frame: Wireframe) -> tuple[np.ndarray, float]:
    """Centre [m] (3,) and half side [m] of the cube every view shows (the rig at rest and
    the ground, plus :data:`PEAK_M`): the same scale in every view."""
    rig = np.vstack([frame.points, frame.ground])
    return (rig.max(0) + rig.min(0)) / 2, np.ptp(rig, axis=0).max() / 2 + PEAK_M


def view_cell(frame: Wireframe) -> tuple[np.ndarray, np.ndarray]:
    """Lower-left corner and size (width, height) [m] on the screen of the projected cube
    of :func:`_view_box`: the cell of one view."""
    centre, span = _view_box(frame)
    signs = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)]) * 2 - 1
    corners = project(centre + span * signs, ELEV_DEG, AZIM_DEG)
    return corners.min(axis=0), np.ptp(corners, axis=0)


def _orientation(ax, frame: Wireframe, at: np.ndarray, labels: bool) -> None:
    """A light ground-plane grid at the supports' ground ends (:data:`GRID_LINES` lines each
    way across the view's cube) and an x/y/z triad at its near corner, its axes named if
    ``labels``: what shows the view's orientation."""
    centre, span = _view_box(frame)
    floor = float(frame.ground[:, 2].min())
    ticks = np.linspace(-span, span, GRID_LINES)
    ends = [((t, -span), (t, span)) for t in ticks] + [((-span, t), (span, t)) for t in ticks]
    a, b = (np.array([(*centre[:2] + p, floor) for p, _ in ends]),
            np.array([(*centre[:2] + q, floor) for _, q in ends]))
    ax.plot(*_segments(a, b, at), color="0.85", lw=0.5, zorder=0)
    origin = np.array([centre[0] - span, centre[1] - span, floor])
    ax.plot(*_segments(np.tile(origin, (3, 1)), origin + 0.35 * span * np.eye(3), at),
            color="0.35", lw=0.8)
    for k, name in enumerate("xyz" if labels else ""):
        ax.text(*(project(origin + 0.45 * span * np.eye(3)[k], ELEV_DEG, AZIM_DEG) + at), name,
                fontsize=7, color="0.35", ha="center", va="center")


def _draw(ax, model: Model, frame: Wireframe, shape: np.ndarray | None, title: str,
          color: str, corner: np.ndarray, labels: bool = True) -> None:
    """One mode view, its cell (:func:`view_cell`) with its lower-left at ``corner`` [m]
    (2,) of a plain 2D axes (axis off, equal scale): the rig projected by :func:`project` at
    :data:`ELEV_DEG`, :data:`AZIM_DEG` over the ground grid and triad (its axes named if
    ``labels``), the title above the cell."""
    lo, size = view_cell(frame)
    at = np.asarray(corner, float) - lo
    _orientation(ax, frame, at, labels)
    _draw_rig(ax, frame, frame.points, at, "0.72", 0.9)
    middle = corner + size / 2
    if shape is not None:
        _draw_rig(ax, frame, moved(model, frame, scaled(model, frame, shape)), at, color, 1.3)
    else:
        ax.text(*middle, "not measured", ha="center", color="0.4")
    ax.text(middle[0], corner[1] + size[1], title, fontsize=8, ha="center", va="bottom")


def _layout(ax, frame: Wireframe, rows: int, cols: int) -> np.ndarray:
    """The views' cells on one axes, ``rows`` x ``cols`` (row 0 on top, gaps of
    :data:`VIEW_GAP` of a cell, the titles' room above): limits set, axis off, equal scale.
    Returns the lower-left corners [m] (rows, cols, 2)."""
    _, size = view_cell(frame)
    pitch = size * (1 + VIEW_GAP[0], 1 + VIEW_GAP[1])
    corners = np.stack(np.meshgrid(np.arange(cols) * pitch[0], -np.arange(rows) * pitch[1]),
                       axis=-1)
    ax.set_xlim(0, (cols - 1) * pitch[0] + size[0])
    ax.set_ylim(-(rows - 1) * pitch[1], size[1] * (1 + VIEW_GAP[1]))
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    return corners


def _vector(shape: dict[str, Any] | None, coordinates: tuple[str, ...]) -> np.ndarray | None:
    if not shape:
        return None
    return np.array([np.nan if shape.get(c) is None else shape[c] for c in coordinates], float)


def plot_shapes(document: dict[str, Any], model: Model, path: Path,
                sensor_positions_m: np.ndarray | None = None) -> Path:
    """Per identified mode: the updated (else initial) model's paired shape and the measured
    one as deformed wireframes over the undeformed rig, with the MAC between them.

    Parameters
    ----------
    document : dict
        The results document (its ``modes`` with shapes and pairing, ``model_modes``).
    model : Model
        The model whose bodies are drawn.
    path : Path
        The PNG file written.
    sensor_positions_m : ndarray, optional
        Sensor positions [m] (n, 3), drawn as points on the hopper's box.

    Returns
    -------
    Path
    """
    coordinates = build_chain(model).coordinates
    frame = wireframe(model, sensor_positions_m)
    models = (document.get("model_modes") or {})
    reference = models.get("after") or models.get("before") or []
    which, number = ("updated model", "updated_model_mode") if models.get("after") else ("initial model", "model_mode")
    modes = document.get("modes", [])
    per_row = 2
    rows = -(-len(modes) // per_row)
    fig = Figure(figsize=(3.1 * 2 * per_row, 3.0 * rows + 0.5))
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=1 - 0.6 / (3.0 * rows + 0.5))
    ax = fig.add_subplot()
    cells = _layout(ax, frame, rows, 2 * per_row)
    for i, mode in enumerate(modes):
        k = mode.get(number)   # the mode of the model drawn (the update pairs the two models' modes)
        ref = reference[k - 1] if isinstance(k, int) and 0 < k <= len(reference) else None
        measured = _vector(mode.get("shape"), coordinates)
        model_shape = None if ref is None else _vector(ref.get("shape"), coordinates)
        if measured is not None and model_shape is not None:
            measured = measured * (np.sign(np.nansum(measured * model_shape)) or 1.0)
        mac = mode.get("mac")
        name = "no paired model mode" if ref is None else \
            f"mode {i + 1}: {which} mode {k}, {ref['frequency_hz']:.2f} Hz"
        left, right = cells[i // per_row, 2 * (i % per_row): 2 * (i % per_row) + 2]
        # the triad named in the first view of each row (every view has the same orientation)
        _draw(ax, model, frame, model_shape, name, "C2", left, labels=i % per_row == 0)
        mac_text = "" if mac is None else f", MAC {mac:.3f}"
        _draw(ax, model, frame, measured,
              f"measured {mode.get('frequency_hz', float('nan')):.2f} Hz{mac_text}", "C0", right,
              labels=False)
    fig.suptitle("mode shapes: model (green) and measured (blue) over the undeformed rig "
                 "(grey); hopper box, rod (thick), supports", fontsize=10)
    return save(fig, path)
