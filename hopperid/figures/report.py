"""report.md and its PNG plots for one test, and campaign_report.md, from a run's results
document and arrays.

Plots (drawn by :mod:`hopperid.figures.plots`, :mod:`hopperid.figures.shapes` and
:mod:`hopperid.figures.operational` with the Agg canvas, no pyplot): per test the FRFs of the
driving point and the largest responses (magnitude in dB re 1 (m/s^2)/N, coherent phase,
coherence) and every channel as small multiples; the stabilization diagram of each test over
its summed FRF (an output-only test's SSI diagram with the harmonics apart); the mode
shapes as wireframes (the 3D rig projected orthographically, one scale for every view),
model and measured side by side; the resonance margins. Numbers in
the tables are rounded to their uncertainty (:mod:`hopperid.formatting`), with units in
every header. matplotlib is imported only when plots are drawn. The figures are drawn in
two processes where a fork is safe (:mod:`hopperid.forked`: matplotlib's drawing is pure
Python, so a second core halves the wall time). What the report needs of the pipeline file
is a :class:`ReportOptions` (:func:`hopperid.pipeline.report.report_options`).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.formatting import format_uncertain, format_value, parameter_unit


@dataclass(frozen=True)
class ReportOptions:
    """What a report needs of its pipeline file.

    Attributes
    ----------
    name : str
        The pipeline's name (the report's title when the document has none).
    pipeline_file : Path
    setup : Path
        The test's setup file (sensor positions, driving points).
    model : Path or None
        The starting model file; None: the setup's.
    band_hz : (float, float)
        Operating band [Hz] of the margins.
    required_ratio : float
        Required separation of a mode from the band, as a fraction of its edge.
    log_frequency : bool
        FRFs on a log-frequency axis.
    all_channels : bool
        Add the small-multiples figure of every channel per test.
    """

    name: str
    pipeline_file: Path
    setup: Path
    model: Path | None
    band_hz: tuple[float, float]
    required_ratio: float
    log_frequency: bool = False
    all_channels: bool = True


def frf_keys(arrays: dict[str, np.ndarray]) -> list[str]:
    """The ``<key>`` of every ``frf.<key>.H`` array, sorted."""
    return sorted(k[len("frf."):-len(".H")] for k in arrays
                  if k.startswith("frf.") and k.endswith(".H"))


def _fmt(value: Any, spec: str = ".4g") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float, np.number)):
        return format(float(value), spec) if np.isfinite(value) else "-"
    return str(value)


def _save(fig, path: Path) -> Path:
    from hopperid.figures.plots import save

    return save(fig, path)


def _rig(options: ReportOptions):
    """The starting model and the setup's sensor positions on the first body (None, None
    when either file cannot be read: the plots that need them are then skipped)."""
    from hopperid.ingest import load_setup
    from hopperid.model import read_model

    try:
        setup = load_setup(options.setup)
        model = read_model(options.model or setup.model)
    except (OSError, ValueError) as exc:
        warnings.warn(f"report: mode-shape and driving-point plots need the setup and model "
                      f"files: {exc}", stacklevel=2)
        return None, None
    return model, setup


def true_parameters(doc: dict[str, Any]) -> dict[str, float]:
    """The true parameters of a virtual-rig test: its logs' truth sidecars
    (``LOG.truth.json``, :mod:`hopperid.rig.truth`); empty for lab data."""
    import json

    true: dict[str, float] = {}
    for log in doc.get("inputs", {}).get("logs", []):
        sidecar = Path(str(log.get("path", ""))).with_suffix(".truth.json")
        if sidecar.is_file():
            true.update(json.loads(sidecar.read_text(encoding="utf-8")).get("true_parameters", {}))
    return true


def plot_jobs(doc: dict[str, Any], arrays: dict[str, np.ndarray], options: ReportOptions,
              out_dir: Path) -> list[tuple[float, Callable[[], Path | None]]]:
    """Every plot the result has data for, as ``(relative cost, draw)`` in report order;
    ``draw()`` writes the PNG and returns its path (None: nothing to draw)."""
    from hopperid.figures import plots as figures
    from hopperid.figures.shapes import plot_shapes
    from hopperid.measurement.driving import driving_channels

    info = {str(f.get("key")): f for f in doc.get("frfs", [])}
    model, setup = _rig(options)
    log_f = options.log_frequency
    jobs: list[tuple[float, Callable[[], Path | None]]] = []
    for k in frf_keys(arrays):
        name, frf = _frf_name(info.get(k, {}), k), info.get(k, {})
        jobs.append((4.0, partial(figures.plot_frf, arrays, k, frf, out_dir / f"frf_{name}.png",
                                  driving=driving_channels(frf, setup, model),
                                  log_frequency=log_f)))
        if options.all_channels:
            jobs.append((4.0, partial(figures.plot_frf_grid, arrays, k, frf,
                                      out_dir / f"frf_{name}_all.png", log_frequency=log_f)))
    if "stabilization.order" in arrays:
        jobs.append(_stabilization_job(arrays, doc, out_dir))
    if doc.get("modes") and model is not None:
        first = model.bodies[0].name
        positions = np.array([s.position_m for s in setup.sensors if s.body == first]
                             ).reshape(-1, 3)
        jobs.append((4.0, partial(plot_shapes, doc, model, out_dir / "mode_shapes.png",
                                  positions)))
    if doc.get("margins"):
        which = "updated" if (doc.get("model_modes") or {}).get("after") else "nominal"
        jobs.append((1.0, partial(figures.plot_margins, doc["margins"], options.band_hz,
                                  options.required_ratio, out_dir / "margins.png",
                                  which)))
    jobs.append((1.0, partial(figures.plot_coverage, (doc.get("update") or {}).get("parameters", {}),
                              true_parameters(doc), out_dir / "coverage.png")))
    return jobs


def _stabilization_job(arrays: dict[str, np.ndarray], doc: dict[str, Any], out_dir: Path
                       ) -> tuple[float, Callable[[], Path | None]]:
    """The stabilization figure: ``ssi_stabilization.png`` of an output-only test (harmonics
    marked apart), else ``stabilization.png`` (over the FRFs)."""
    if (doc.get("identify") or {}).get("output_only"):
        from hopperid.figures.operational import plot_ssi_stabilization

        return 2.0, partial(plot_ssi_stabilization, arrays, doc, out_dir / "ssi_stabilization.png")
    from hopperid.figures.plots import plot_stabilization

    return 2.0, partial(plot_stabilization, arrays, doc, out_dir / "stabilization.png")


def make_plots(doc: dict[str, Any], arrays: dict[str, np.ndarray], options: ReportOptions,
               out_dir: Path) -> list[Path]:
    """Draw every plot the result has data for (split over two processes where a fork is
    safe, :mod:`hopperid.forked`); return the PNG paths in report order."""
    from hopperid.forked import idle_cores, run_jobs

    jobs = plot_jobs(doc, arrays, options, out_dir)
    paths = run_jobs([draw for _, draw in jobs], [cost for cost, _ in jobs], workers=idle_cores())
    return [p for p in paths if p is not None]


def _frf_name(info: dict[str, Any], key: str) -> str:
    """``"0_chirp"``: the FRF's key and its test's excitation, as a file-name part."""
    kind = str(info.get("excitation") or "").replace(" ", "-")
    return f"{key}_{kind}" if kind else str(key)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def _modes_md(doc: dict[str, Any]) -> list[str]:
    updated = bool((doc.get("model_modes") or {}).get("after"))
    rows = [[str(i), format_uncertain(m.get("frequency_hz"), m.get("frequency_std_hz")),
             format_uncertain(_pct(m.get("damping_ratio")), _pct(m.get("damping_ratio_std"))),
             format_value(m.get("mpc"), decimals=3), format_value(m.get("mac"), decimals=3),
             _fmt(m.get("model_mode")), format_value(m.get("initial_model_frequency_hz"), decimals=2)]
            + ([_fmt(m.get("updated_model_mode")), format_value(m.get("updated_model_frequency_hz"), decimals=2)]
               if updated else [])
            for i, m in enumerate(doc.get("modes", []), start=1)]
    lines = ["## Identified modes", ""]
    lines += _table(["mode", "f [Hz]", "ζ [%]", "MPC [-]", "MAC to initial model [-]", "initial model mode",
                     "initial model f [Hz]"] + (["updated model mode", "updated model f [Hz]"] if updated else []),
                    rows)
    missing = doc.get("not_observed", [])
    if missing:
        lines += ["", "Not observed: " + "; ".join(
            f"initial model mode {_fmt(m.get('model_mode'))} "
            f"({format_value(m.get('frequency_hz'), 'Hz', decimals=2)}): "
            f"{m.get('reason', '')}" for m in missing)]
    return lines


def _harmonics_md(doc: dict[str, Any]) -> list[str]:
    """The harmonics table of an output-only test ([] for an FRF test): lines of the
    running machine, apart from the modes."""
    if not (doc.get("identify") or {}).get("output_only"):
        return []
    rows = [[f"h{i}", format_value(h.get("frequency_hz"), decimals=4), _fmt(h.get("multiple")),
             format_value(_pct(h.get("damping_ratio")), decimals=3), _fmt(h.get("evidence"))]
            for i, h in enumerate(doc.get("harmonics", []), start=1)]
    why = doc["identify"].get("output_only_reason") or "output-only"
    lines = ["## Harmonics (lines of the running machine, not modes)", "",
             f"Output-only test ({why}). These spectral lines are the machine's (the "
             "operating frequency and its multiples), told apart from the modes; mass scale "
             f"{doc.get('mass_scale', 'undetermined')}.", ""]
    return lines + (_table(["harmonic", "f [Hz]", "multiple", "pole ζ [%]", "evidence"], rows)
                    if rows else ["None found."])


def _pct(value: Any) -> Any:
    return None if value is None else 100 * value


def _overall(value: Any) -> Any:
    """An FRF error given per FRF (``{..., "all": x}``) or as one number."""
    return value.get("all") if isinstance(value, dict) else value


def _iterations(update: dict[str, Any]) -> int:
    n = update.get("n_iterations")
    return int(n) if isinstance(n, int) else max(len(update.get("iterations", [])) - 1, 0)


def _update_md(doc: dict[str, Any]) -> list[str]:
    update = doc.get("update") or {}
    params = update.get("parameters", {})
    if not params:
        note = doc.get("update_note") or "no update"
        return ["## Model update", "", note[:1].upper() + note[1:] + "."]
    rows = [[name, parameter_unit(name) or "-", format_value(p.get("initial")),
             format_uncertain(p.get("value"), p.get("std")) if p.get("std") is not None
             else f"{format_value(p.get('value'))} (undetermined)",
             format_value(p["value"] / p["initial"], decimals=3)
             if p.get("initial") and p.get("value") is not None else "-"]
            for name, p in params.items()]
    lines = ["## Model update", ""] + _table(
        ["parameter", "unit", "initial", "updated ± std", "updated / initial [-]"], rows)
    lines += ["", _fit_line(update)]
    before = doc.get("model_modes", {}).get("before", [])
    after = doc.get("model_modes", {}).get("after") or []
    if before or after:
        n = max(len(before), len(after))
        get = lambda xs, i, k: xs[i].get(k) if i < len(xs) else None  # noqa: E731
        rows = [[str(i + 1), format_value(get(before, i, "frequency_hz"), decimals=2),
                 format_value(get(after, i, "frequency_hz"), decimals=2),
                 format_value(_pct(get(before, i, "damping_ratio")), decimals=2),
                 format_value(_pct(get(after, i, "damping_ratio")), decimals=2)]
                for i in range(n)]
        lines += ["", "Model modes (natural frequency |λ|/2π, damping ratio ζ):", ""]
        lines += _table(["mode", "f initial [Hz]", "f updated [Hz]", "ζ initial [%]",
                         "ζ updated [%]"], rows)
    return lines


def _fit_line(update: dict[str, Any]) -> str:
    """The FRF fit's error before and after, or the modal fit's method and what it cannot
    determine."""
    if "frf_error_db" not in update:
        missing = "; ".join(update.get("undetermined", []))
        return (f"{update.get('method', 'modal fit')}, "
                f"{'converged' if update.get('converged') else 'not converged'}. "
                f"Not determined: {missing or '-'}.")
    err = update.get("frf_error_db", {})
    n = _iterations(update)
    return (f"FRF error: {format_value(_overall(err.get('before')), 'dB', decimals=2)} "
            f"before, {format_value(_overall(err.get('after')), 'dB', decimals=2)} "
            f"after; {n} iteration{'' if n == 1 else 's'}.")


def _margins_md(doc: dict[str, Any], options: ReportOptions) -> list[str]:
    lo, hi = options.band_hz
    band = f"frequency {lo:.2f} Hz" if lo == hi else f"band {lo:.2f}-{hi:.2f} Hz"
    which = "updated" if (doc.get("model_modes") or {}).get("after") else "nominal"
    rows = [[str(m.get("mode", k)), format_value(m.get("frequency_hz"), decimals=2),
             format_value(m.get("margin_hz"), decimals=2),
             format_value(_pct(m.get("margin_ratio")), decimals=1), _fmt(m.get("side")),
             _fmt(m.get("clear"))] for k, m in enumerate(doc.get("margins", []), start=1)]
    return ([f"## Resonance margins of the {which} model (operating {band}, required "
             f"separation {100 * options.required_ratio:g} %)", ""]
            + _table(["mode", "f [Hz]", "margin [Hz]", "margin [% of operating]", "side",
                      "clear"], rows))


def _inputs_md(doc: dict[str, Any]) -> list[str]:
    inputs = doc.get("inputs", {})
    lines = ["## Inputs", "", f"- setup: `{inputs.get('setup', '-')}`",
             f"- model: `{inputs.get('model', '-')}`"]
    for log in inputs.get("logs", []):
        lines.append(f"- log `{log.get('path')}` (sha256 {str(log.get('sha256', ''))[:12]}): "
                     + ", ".join(f"{s.get('topic')} {s.get('samples')} samples, "
                                 f"{s.get('gaps')} gaps" for s in log.get("streams", [])))
    return lines


def report_markdown(doc: dict[str, Any], notes: Sequence[str], options: ReportOptions,
                    plots: list[Path], cache_hit: bool = False) -> str:
    """The text of report.md of a results document and the run's ``notes`` (warnings not in
    the document); ``plots`` are linked by file name, relative to the report."""
    meta = doc.get("pipeline", {})
    lines = [f"# {meta.get('name', options.name)}: test report", "",
             f"Pipeline `{options.pipeline_file}`, hopperid {meta.get('hopperid_version', '-')}, "
             f"created {meta.get('created_utc', '-')}; result "
             f"{'reused from the cache' if cache_hit else 'computed'}.", "",
             f"**Verdict:** {doc.get('verdict', '-')}", ""]
    from hopperid.design.step import design_markdown

    for section in (_inputs_md(doc), _modes_md(doc), _harmonics_md(doc), _update_md(doc),
                    _margins_md(doc, options),
                    design_markdown(doc)):
        lines += section + [""] if section else []
    lines += ["## Plots", ""] + ([f"![{p.stem}]({p.name})" for p in plots] or ["Not drawn."]) + [""]
    warn = [*doc.get("warnings", []), *(w for w in notes if w not in doc.get("warnings", []))]
    lines += ["## Warnings", ""] + ([f"- {w}" for w in warn] or ["None."])
    return "\n".join(lines) + "\n"


def write_report(doc: dict[str, Any], arrays: dict[str, np.ndarray], notes: Sequence[str],
                 options: ReportOptions, out_dir: str | Path, *, cache_hit: bool = False,
                 plots: bool = True) -> tuple[Path, list[Path]]:
    """Draw the plots (if ``plots``) and write report.md into ``out_dir``; return (report,
    PNGs)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plots = make_plots(doc, arrays, options, out) if plots else []
    report = out / "report.md"
    report.write_text(report_markdown(doc, notes, options, plots, cache_hit), encoding="utf-8")
    return report, plots


def plot_series(table: Any, kind: str, quantity: str, title: str, path: Path, *,
                relative: bool, flagged: set[str], limit: float | None = None) -> Path:
    """One line per item of ``kind``/``quantity`` over test order (flagged items bold)."""
    rows = table[(table["kind"] == kind) & (table["quantity"] == quantity)
                 & (table["status"] == "ok")]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    for item, group in rows.groupby("item", sort=True):
        values = group["value"].to_numpy(float)
        scale = float(np.nanmedian(values)) if relative else 1.0
        bold = item in flagged
        ax.plot(group["order"], values / (scale or 1.0), "o-", ms=3, lw=2.2 if bold else 0.9,
                label=f"{item}{' (trend)' if bold else ''}")
    if limit is not None:
        ax.axhline(limit, color="C3", ls="--", lw=1, label="required")
    ax.set_xlabel("test order")
    ax.set_ylabel(f"{quantity} / median" if relative else quantity)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title)
    return _save(fig, path)


def write_campaign_report(name: str, required_ratio: float, records: Any, table: Any,
                          trends: Any, out_dir: str | Path) -> tuple[Path, list[Path]]:
    """campaign_report.md of the campaign ``name`` with the tests (``records``: each with
    ``order``, ``name``, ``status``, ``document``, ``error``), failures, flagged trends and
    trend plots (``table``: the campaign table; the margins against ``required_ratio``)."""
    out = Path(out_dir)
    flagged = [t for t in trends if t.flagged]
    names = {t.item for t in flagged}
    plots = []
    for kind, quantity, relative, limit, title in (
            ("parameter", "value", True, None, "updated parameters (relative to their median)"),
            ("margin", "margin_ratio", False, required_ratio,
             "resonance margin ratios")):
        if ((table["kind"] == kind) & (table["status"] == "ok")).any():
            plots.append(plot_series(table, kind, quantity, title, out / f"trend_{kind}.png",
                                     relative=relative, flagged=names, limit=limit))
    rows = [[str(r.order), r.name, r.status, _fmt((r.document or {}).get("verdict")),
             r.error.replace("|", "/") or "-"] for r in records]
    lines = [f"# {name}: campaign report", "",
             f"{len(records)} tests, {sum(r.status != 'ok' for r in records)} failed.", "",
             "## Tests", ""] + _table(["order", "test", "status", "verdict", "error"], rows)
    lines += ["", "## Trends", ""] + ([f"- **{t.statement}**" for t in flagged] or
                                      ["No trend flagged."])
    lines += ["", "## Plots", ""] + [f"![{p.stem}]({p.name})" for p in plots]
    report = out / "campaign_report.md"
    report.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return report, plots
