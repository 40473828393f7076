"""The default layout: tabs, each readable as it opens.

Static content (overview, FRFs, stabilization, modal table, MAC, the rig at rest, the
update's cost and parameters) shows whatever timeline is active. The time panel starts on
``time`` (raw signals); tab names say which timeline animates the rest: ``mode_phase``
(press play) for the mode shapes, ``iteration`` for the converging FRF.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from hopperid.review.inputs import ReviewInputs
from hopperid.review.paths import ITERATION, MODE_PHASE, TIME, mode_path, pair_path, slug, stream_path
from hopperid.review.signals import quantity_groups


def _pair_view(base: str, name: str) -> rrb.Vertical:
    return rrb.Vertical(
        rrb.BarChartView(origin=f"{base}/magnitude", name=f"{name}: magnitude [dB] vs frequency [Hz]"),
        rrb.BarChartView(origin=f"{base}/phase", name=f"{name}: phase [deg] vs frequency [Hz]"),
        rrb.BarChartView(origin=f"{base}/coherence", name=f"{name}: coherence vs frequency [Hz]"),
        row_shares=[3, 2, 1], name=name)


def frf_tab(inputs: ReviewInputs) -> rrb.Tabs:
    """One tab per (output, excitation): magnitude, phase, coherence."""
    views = [_pair_view(pair_path(o, i), f"{o} / {i}")
             for frf in inputs.frfs for o in frf.outputs for i in frf.inputs]
    return rrb.Tabs(*views, name="FRF (static)")


def signals_tab(inputs: ReviewInputs) -> rrb.Tabs:
    """One tab per stream: a time plot per quantity and the gap log."""
    tabs = []
    full = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                 end=rrb.TimeRangeBoundary.infinite()))
    for trace in inputs.streams:
        plots = [rrb.TimeSeriesView(origin=g, name=f"{trace.topic}: {g.rsplit('/', 1)[1]}", axis_x=full)
                 for g in quantity_groups(trace)]
        if trace.gap_index.size:
            plots.append(rrb.TextLogView(origin=f"{stream_path(trace.log, trace.topic)}/events", name="gaps"))
        tabs.append(rrb.Vertical(*plots, name=f"{trace.log}: {trace.topic}"))
    return rrb.Tabs(*tabs, name=f"Signals (timeline {TIME})")


def modes_tab(inputs: ReviewInputs) -> rrb.Tabs:
    """One tab per mode: the shape sets side by side."""
    count = max(s.frequency_hz.size for s in inputs.shapes)
    tabs = []
    for k in range(count):
        views = [rrb.Spatial3DView(origin=mode_path(k, s.label), name=f"{s.label} {s.frequency_hz[k]:.2f} Hz")
                 for s in inputs.shapes if k < s.frequency_hz.size]
        tabs.append(rrb.Horizontal(*views, name=f"mode {k + 1}"))
    return rrb.Tabs(*tabs, name=f"Modes (timeline {MODE_PHASE}, play)")


def update_tab(inputs: ReviewInputs) -> rrb.Vertical:
    """Cost, parameters / initial, their table, and the converging FRF per pair."""
    update = inputs.update
    top = rrb.Horizontal(
        rrb.BarChartView(origin="update/cost", name="cost vs iteration"),
        rrb.BarChartView(origin="update/parameters", name="parameter / initial vs iteration"),
        rrb.TextDocumentView(origin="update/table", name="values"))
    parts: list[rrb.Container | rrb.View] = [top]
    if update.model_frf is not None and inputs.frfs:
        parts.append(rrb.Tabs(*[
            rrb.BarChartView(origin=f"update/frf/{pair_path(o, i).removeprefix('frf/')}",
                             name=f"{o} / {i}: magnitude [dB] at the iteration (timeline {ITERATION})")
            for frf in inputs.frfs for o in frf.outputs for i in frf.inputs]))
    return rrb.Vertical(*parts, name="Update")


def overview_tab(inputs: ReviewInputs) -> rrb.Horizontal:
    """Notes, modal table and MAC, the rig at rest, the first FRF."""
    left = [rrb.TextDocumentView(origin="overview", name=inputs.title)]
    if inputs.modal is not None:
        left += [rrb.TextDocumentView(origin="modal/table", name="modal table"),
                 rrb.TensorView(origin="modal/mac", name="MAC (identified x model)")]
    right: list[rrb.Container | rrb.View] = []
    if inputs.geometry is not None:
        right.append(rrb.Spatial3DView(origin="geometry", name="rig at rest"))
    if inputs.frfs:
        o, i = inputs.frfs[0].outputs[0], inputs.frfs[0].inputs[0]
        right.append(rrb.BarChartView(origin=f"{pair_path(o, i)}/magnitude", name=f"{o} / {i} [dB] vs [Hz]"))
    return rrb.Horizontal(rrb.Vertical(*left), *([rrb.Vertical(*right)] if right else []), name="Overview")


def review_blueprint(inputs: ReviewInputs) -> rrb.Blueprint:
    """The default blueprint for ``inputs``: an overview tab first, then one tab per stage."""
    tabs: list[rrb.Container] = [overview_tab(inputs)]
    if inputs.frfs:
        tabs.append(frf_tab(inputs))
    if inputs.stabilization is not None:
        tabs.append(rrb.Spatial2DView(origin="stabilization", name="Stabilization (order vs frequency [Hz])"))
    if inputs.shapes:
        tabs.append(modes_tab(inputs))
    if inputs.update is not None:
        tabs.append(update_tab(inputs))
    if inputs.streams:
        tabs.append(signals_tab(inputs))
    start = TIME if inputs.streams else (MODE_PHASE if inputs.shapes else ITERATION)
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=0), rrb.TimePanel(timeline=start, play_state="paused"),
                         rrb.SelectionPanel(state="collapsed"), rrb.BlueprintPanel(state="collapsed"),
                         auto_views=False)


__all__ = ["review_blueprint", "slug"]
