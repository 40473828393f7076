"""The default layout: tabs, each readable as it opens, on whatever timeline is active.

FRFs, the stabilization diagram, the MAC, the update's plots, the signals' strip charts and
the rig are static 2D/3D drawings; the mode animations are on ``mode_phase`` and on
``time`` (a cycle over the first second, where the viewer opens), so they are right on
either; the gap logs are on ``time``. Every 3D view has the same fixed camera relative to its rig
(the eye does not refit per frame, and a mode's shape sets, each in a view of its own side
by side, are seen alike). Few views: the web viewer's load time grows with them, hidden tabs'
included (``docs/review.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun.blueprint as rrb

from hopperid.review.frfs import grid_bounds, largest_bounds
from hopperid.review.geometry import GHOST_ROOT, camera
from hopperid.review.inputs import Geometry, ModalReview, ReviewInputs, ShapeAnimation
from hopperid.review.modal import mac_bounds, stabilization_bounds
from hopperid.formatting import format_value
from hopperid.review.paths import HARMONICS_TABLE_PATH, SPECTRA_PATH, TIME, grid_path, largest_path, \
    log_path, mode_path, slug
from hopperid.review.plot2d import Plot
from hopperid.review.signals import logs, strip_bounds
from hopperid.review.spectra import spectra_plot
from hopperid.review.update import CONVERGING_PATH, converging_bounds, converging_frfs, cost_plot, ratio_plot


@dataclass(frozen=True)
class Start:
    """Where the viewer opens: top tab, the tab inside it (a test's view, a mode, a log),
    timeline, playing or paused."""

    tab: int = 0
    inner: int = 0
    timeline: str = TIME
    playing: bool = False


WHITE = (255, 255, 255)


def _bounds(x: tuple[float, float], y: tuple[float, float]) -> rrb.VisualBounds2D:
    return rrb.VisualBounds2D(x_range=list(x), y_range=list(y))


def scene_view(origin: str, name: str, bounds: tuple[tuple[float, float], tuple[float, float]]) -> rrb.Spatial2DView:
    """A 2D view framed on scene ranges ``bounds``, white behind (the plots' text is dark in
    either viewer theme)."""
    return rrb.Spatial2DView(origin=origin, name=name, visual_bounds=_bounds(*bounds), background=WHITE)


def plot_view(origin: str, name: str, plot: Plot) -> rrb.Spatial2DView:
    """A 2D view framed on ``plot`` with its labels."""
    return scene_view(origin, name, plot.bounds())


def eye(geometry: Geometry) -> rrb.EyeControls3D:
    """The fixed camera of every rig view."""
    position, target = camera(geometry)
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=target, eye_up=(0, 0, 1))


def rig_view(origin: str, name: str, geometry: Geometry, ghost: bool = False) -> rrb.Spatial3DView:
    """A 3D view of the rig with the fixed camera (and the undeformed ghost), on a light
    background (the rig's dark lines read in either viewer theme)."""
    contents = ["$origin/**"] + ([f"/{GHOST_ROOT}/**"] if ghost else [])
    return rrb.Spatial3DView(origin=origin, name=name, contents=contents, eye_controls=eye(geometry),
                             background=(250, 250, 250))


def set_name(label: str) -> str:
    """What a shape set is called: ``"initial model"`` (the pipeline pairs with the nominal
    model) or its label."""
    return "initial model" if label == "model" else label


def frf_tab(inputs: ReviewInputs, inner: int = 0) -> rrb.Tabs:
    """Two views per test: its largest responses, then every pair small."""
    views = []
    for frf in inputs.frfs:
        test = ", ".join(frf.inputs)
        views += [scene_view(largest_path(frf.inputs), f"{test}: largest responses", largest_bounds(frf)),
                  scene_view(grid_path(frf.inputs), f"{test}: every channel", grid_bounds(frf))]
    return rrb.Tabs(*views, name="FRFs (dB over Hz)", active_tab=min(inner, max(len(views) - 1, 0)))


def signals_tab(inputs: ReviewInputs, inner: int = 0) -> rrb.Tabs:
    """One tab per log: its strip charts in one view, and its gap log when it has gaps."""
    tabs: list[rrb.Container | rrb.View] = []
    for log, traces in logs(inputs.streams).items():
        view = scene_view(log_path(log), f"{log}: every stream vs time [s]", strip_bounds(traces))
        if any(t.gap_index.size for t in traces):
            tabs.append(rrb.Vertical(view, rrb.TextLogView(origin=log_path(log), name="gaps"), name=log,
                                     row_shares=[4, 1]))
        else:
            tabs.append(view)
    return rrb.Tabs(*tabs, name="Signals (vs time [s])", active_tab=min(inner, max(len(tabs) - 1, 0)))


def mode_title(shapes: ShapeAnimation, k: int, modal: ModalReview | None) -> str:
    """``initial-model mode 3: 12.58 Hz, ζ 10.5 %, MAC 1.00 (identified 3), largest motion drawn 40 mm``."""
    text = f"{set_name(shapes.label).replace(' ', '-')} mode {k + 1}: {format_value(shapes.frequency_hz[k])} Hz"
    if np.isfinite(shapes.damping_ratio[k]):
        text += f", ζ {format_value(100 * shapes.damping_ratio[k], digits=3)} %"
    if modal is not None:
        pairs = [(r, int(m)) for r, m in enumerate(modal.model_mode) if m >= 0]
        if shapes.label == "model":
            match = [(r, m) for r, m in pairs if m == k]
        else:   # the identified mode of this frequency (modes without a shape have no animation)
            match = [(r, m) for r, m in pairs if np.isclose(modal.frequency_hz[r], shapes.frequency_hz[k])]
        if match:
            r, m = match[0]
            other = f"identified {r + 1}" if shapes.label == "model" else f"initial-model {m + 1}"
            text += f", MAC {modal.mac[r, m]:.2f} ({other})"
    return text + f", largest motion drawn {1000 * shapes.peak_m:.0f} mm"


def mac_rig_views(inputs: ReviewInputs) -> list[rrb.View]:
    """The MAC drawn as cells and the rig at rest (the Modes tab's last sub-tab)."""
    views: list[rrb.View] = []
    if inputs.modal is not None:
        views.append(rrb.Spatial2DView(origin="modal/mac", name="MAC (identified x model)",
                                       contents=["$origin/**", "- $origin/matrix"],
                                       visual_bounds=_bounds(*mac_bounds(inputs.modal)), background=WHITE))
    if inputs.geometry is not None:
        views.append(rig_view("geometry", "rig at rest (model file and setup)", inputs.geometry))
    return views


def mode_views(inputs: ReviewInputs, k: int) -> rrb.Horizontal:
    """Mode ``k`` of every shape set that has it, a view each, side by side, every view with
    the same camera on its own rig (each view holds only its set's entities: the viewer's
    load time grows with views times entities)."""
    views = [rig_view(mode_path(k, s.label), set_name(s.label), inputs.geometry, ghost=True)
             for s in inputs.shapes if k < s.frequency_hz.size]
    return rrb.Horizontal(*views, name=f"mode {k + 1}")


def modes_tab(inputs: ReviewInputs, inner: int = 0) -> rrb.Tabs:
    """One tab per mode: the shape sets side by side, a view each with the same fixed camera;
    then the MAC and the rig at rest."""
    count = max((s.frequency_hz.size for s in inputs.shapes), default=0)
    tabs: list[rrb.Container] = []
    for k in range(count):   # the sets' titles are in the scene, above each rig
        tabs.append(mode_views(inputs, k))
    extra = mac_rig_views(inputs)
    if extra:
        tabs.append(rrb.Horizontal(*extra, name="MAC, rig at rest"))
    name = "Modes (press play)" if count else "MAC, rig at rest"
    return rrb.Tabs(*tabs, name=name, active_tab=min(inner, len(tabs) - 1))


def update_tab(inputs: ReviewInputs, inner: int = 0) -> rrb.Vertical:
    """Cost and parameter lines and the table, over the model FRF of every iteration."""
    update = inputs.update
    top = rrb.Horizontal(plot_view("update/cost", "cost vs iteration (log)", cost_plot(update)),
                         plot_view("update/parameters", "parameter / initial vs iteration", ratio_plot(update)),
                         rrb.TextDocumentView(origin="update/table", name="updated parameters"),
                         column_shares=[2, 2, 3])
    frfs = converging_frfs(update, inputs.frfs)
    if not frfs:
        return rrb.Vertical(top, name="Update")
    return rrb.Vertical(top, scene_view(CONVERGING_PATH, "largest responses: the model at each iteration",
                                        converging_bounds(frfs)), name="Update", row_shares=[2, 3])


def overview_tab(inputs: ReviewInputs) -> rrb.Horizontal:
    """The modal table with the MAC values, and the notes: text only, so that the tab the
    viewer opens on is drawn without compiling any 2D or 3D renderer (seconds in a
    software-rendered browser)."""
    views: list[rrb.View] = []
    if inputs.modal is not None:
        views.append(rrb.TextDocumentView(origin="modal/table", name="modal table and MAC"))
    if inputs.spectra is not None:
        views.append(rrb.TextDocumentView(origin=HARMONICS_TABLE_PATH, name="harmonics (not modes)"))
    views.append(rrb.TextDocumentView(origin="overview", name=inputs.title))
    return rrb.Horizontal(*views, name="Overview")


def review_blueprint(inputs: ReviewInputs, start: Start = Start()) -> rrb.Blueprint:
    """The default blueprint for ``inputs``: an overview tab first, then one tab per stage."""
    tabs: list[rrb.Container | rrb.View] = [overview_tab(inputs)]
    inner = start.inner
    if inputs.frfs:
        tabs.append(frf_tab(inputs, inner))
    if inputs.stabilization is not None:
        tabs.append(scene_view("stabilization", "Stabilization (order vs frequency [Hz])",
                               stabilization_bounds(inputs.stabilization)))
    if inputs.spectra is not None:
        tabs.append(scene_view(SPECTRA_PATH, "Spectra: modes and harmonics (dB over Hz)",
                               spectra_plot(inputs.spectra).bounds()))
    if inputs.shapes or mac_rig_views(inputs):
        tabs.append(modes_tab(inputs, inner))
    if inputs.update is not None:
        tabs.append(update_tab(inputs, inner))
    if inputs.streams:
        tabs.append(signals_tab(inputs, inner))
    play = "playing" if start.playing else "paused"
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=min(start.tab, len(tabs) - 1)),
                         rrb.TimePanel(timeline=start.timeline, play_state=play, loop_mode="all", state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"), rrb.BlueprintPanel(state="collapsed"),
                         auto_views=False)


def tab_names(inputs: ReviewInputs) -> list[str]:
    """Names of the top tabs, in order (for tests and screenshots)."""
    names = ["Overview"] + (["FRFs"] if inputs.frfs else []) + (["Stabilization"] if inputs.stabilization else [])
    names += ["Spectra"] if inputs.spectra else []
    names += (["Modes"] if inputs.shapes or inputs.modal or inputs.geometry else [])
    names += ["Update"] if inputs.update else []
    return names + (["Signals"] if inputs.streams else [])


__all__ = ["Start", "review_blueprint", "slug", "tab_names"]
