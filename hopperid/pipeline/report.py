"""report.md and its PNG plots for one test.

Plots are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no
pyplot, no global backend switch): FRF overlays (measured vs model initial and updated,
magnitude [dB] and phase [deg]), the stabilization diagram, mode shapes (bars of the
coordinates, measured vs updated model) and resonance margins (modes vs the operating
band). matplotlib is imported only here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hopperid.pipeline.results import TestResult, frf_keys
from hopperid.pipeline.settings import PipelineSettings

_MODEL_STYLES = (("model_initial", "model initial", "C1", "--"),
                 ("model_updated", "model updated", "C2", "-"))


def _fmt(value: Any, spec: str = ".4g") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float, np.number)):
        return format(float(value), spec) if np.isfinite(value) else "-"
    return str(value)


def _human(model_mode: Any) -> str:
    """A 0-based ``model_mode`` index as the 1-based mode number people read."""
    return str(model_mode + 1) if isinstance(model_mode, int) else "-"


def _pm(value: Any, std: Any, spec: str = ".4g") -> str:
    return _fmt(value, spec) if std is None else f"{_fmt(value, spec)} ± {_fmt(std, '.2g')}"


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=100)
    return path


def _db(h: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.abs(h))


def plot_frf(arrays: dict[str, np.ndarray], key: str, info: dict[str, Any], path: Path) -> Path:
    """Measured FRF of ``key`` against the initial and updated model, per channel and input."""
    f = arrays[f"frf.{key}.frequency_hz"]
    h = arrays[f"frf.{key}.H"]
    n_ch, n_in = h.shape[0], h.shape[1]
    channels = info.get("channels") or [f"ch{c}" for c in range(n_ch)]
    inputs = info.get("inputs") or [f"in{i}" for i in range(n_in)]
    height = 1.7 * n_ch + 1.2
    fig = Figure(figsize=(5 * n_in + 4, height))
    axes = fig.subplots(n_ch, 2 * n_in, squeeze=False, sharex=True)
    fig.subplots_adjust(left=0.12, right=0.98, bottom=0.6 / height, top=1 - 0.6 / height,
                        wspace=0.3, hspace=0.15)
    for c in range(n_ch):
        for i in range(n_in):
            mag, ph = axes[c, 2 * i], axes[c, 2 * i + 1]
            curves = [("H", "measured", "C0", "-")] + [s for s in _MODEL_STYLES
                                                      if f"frf.{key}.{s[0]}" in arrays]
            for name, label, color, style in curves:
                data = arrays[f"frf.{key}.{name}"][c, i]
                mag.plot(f, _db(data), style, color=color, lw=0.9, label=label)
                ph.plot(f, np.degrees(np.angle(data)), style, color=color, lw=0.9)
            mag.set_ylabel(f"{channels[c]}\n/{inputs[i]} [dB]", fontsize=7)
            ph.set_ylim(-185, 185)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    fig.suptitle(f"FRF {key}: magnitude [dB] and phase [deg]")
    return _save(fig, path)


def plot_stabilization(arrays: dict[str, np.ndarray], modes: list[dict], path: Path) -> Path:
    """Stabilization diagram: poles by model order, stable ones filled; selected modes dashed."""
    order = arrays["stabilization.order"]
    freq = arrays["stabilization.frequency_hz"]
    stable = arrays["stabilization.stable"].astype(bool)
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.subplots()
    ax.plot(freq[~stable], order[~stable], "x", color="0.6", ms=3, label="not stable")
    ax.plot(freq[stable], order[stable], "o", color="C0", ms=3, label="stable")
    for m in modes:
        if m.get("frequency_hz") is not None:
            ax.axvline(m["frequency_hz"], color="C3", ls="--", lw=0.8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("model order")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("stabilization diagram (dashed: selected modes)")
    return _save(fig, path)


def _model_shape(document: dict[str, Any], mode: dict[str, Any]) -> dict[str, float] | None:
    after = document.get("model_modes", {}).get("after", [])
    n = mode.get("model_mode")
    if isinstance(n, int) and 0 <= n < len(after):
        return after[n].get("shape")
    return None


def plot_shapes(document: dict[str, Any], path: Path) -> Path:
    """One bar chart per identified mode: measured shape vs the paired updated-model shape."""
    modes = document.get("modes", [])
    cols = min(len(modes), 4)
    rows = -(-len(modes) // cols)
    fig = Figure(figsize=(3.2 * cols, 2.8 * rows))
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.12, top=0.92, wspace=0.3, hspace=0.6)
    for ax, mode in zip(axes, modes):
        shape = mode.get("shape") or {}
        names = list(shape)
        x = np.arange(len(names))
        measured = np.array([shape[n] if shape[n] is not None else np.nan for n in names], float)
        ax.bar(x - 0.2, measured, 0.4, label="measured")
        model = _model_shape(document, mode)
        if model:
            m = np.array([model.get(n, np.nan) for n in names], dtype=float)
            m = m * (np.sign(np.nansum(m * measured)) or 1.0)
            ax.bar(x + 0.2, m, 0.4, label=f"model mode {mode['model_mode'] + 1}")
        ax.set_xticks(x, names, fontsize=7, rotation=45)
        ax.set_title(f"{_fmt(mode.get('frequency_hz'))} Hz, MAC {_fmt(mode.get('mac'), '.3f')}",
                     fontsize=9)
        ax.legend(fontsize=6)
    for ax in axes[len(modes):]:
        ax.set_visible(False)
    return _save(fig, path)


def plot_margins(margins: list[dict], settings: PipelineSettings, path: Path) -> Path:
    """Model modes on a frequency axis against the operating band and the required clearance."""
    lo, hi = settings.margins.band_hz
    r = settings.margins.required_ratio
    fig = Figure(figsize=(8, 2.8), layout="constrained")
    ax = fig.subplots()
    ax.axvspan(lo * (1 - r), hi * (1 + r), color="C3", alpha=0.12,
               label=f"required clearance ({100 * r:.0f} %)")
    ax.axvspan(lo, hi if hi > lo else lo * 1.002, color="C3", alpha=0.5, label="operating")
    for k, m in enumerate(margins):
        f = m.get("frequency_hz")
        if f is None:
            continue
        color = "C2" if m.get("clear") else "C3"
        ax.plot([f, f], [0, 1], color=color, lw=2)
        ax.annotate(f"{f:.2f} Hz\n{_fmt(m.get('margin_ratio'), '.2f')}", (f, 1.02),
                    fontsize=7, ha="center")
    ax.set_ylim(0, 1.35)
    ax.set_yticks([])
    ax.set_xlabel("frequency [Hz]")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("resonance margins (green: clear, red: not clear)")
    return _save(fig, path)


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


def plot_coverage(parameters: dict[str, dict], true: dict[str, float], path: Path) -> Path | None:
    """``(updated - true) / std`` per parameter against +-2 (only parameters the truth sets
    and the update determines); None if there is none."""
    rows = [(n, (p["value"] - true[n]) / p["std"]) for n, p in parameters.items()
            if n in true and p.get("std") and p.get("value") is not None]
    if not rows:
        return None
    fig = Figure(figsize=(8, 2.8), layout="constrained")
    ax = fig.subplots()
    names, z = zip(*rows)
    ax.axhspan(-2, 2, color="C2", alpha=0.15, label="within 2 std")
    ax.bar(range(len(z)), z, color=["C0" if abs(v) <= 2 else "C3" for v in z])
    ax.set_xticks(range(len(z)), [n.replace("support.", "") for n in names], fontsize=7)
    ax.set_ylabel("(updated - true) / std")
    ax.legend(fontsize=7)
    ax.set_title(f"coverage against the rig's truth: {sum(abs(v) <= 2 for v in z)} of {len(z)} "
                 "within 2 std")
    return _save(fig, path)


def make_plots(result: TestResult, settings: PipelineSettings, out_dir: Path) -> list[Path]:
    """Draw every plot the result has data for; return the PNG paths."""
    doc, arrays = result.document, result.arrays
    info = {f.get("key"): f for f in doc.get("frfs", [])}
    plots = [plot_frf(arrays, k, info.get(k, {}), out_dir / f"frf_{k}.png")
             for k in frf_keys(arrays)]
    if "stabilization.order" in arrays:
        plots.append(plot_stabilization(arrays, doc.get("modes", []),
                                        out_dir / "stabilization.png"))
    if doc.get("modes"):
        plots.append(plot_shapes(doc, out_dir / "mode_shapes.png"))
    if doc.get("margins"):
        plots.append(plot_margins(doc["margins"], settings, out_dir / "margins.png"))
    coverage = plot_coverage((doc.get("update") or {}).get("parameters", {}), true_parameters(doc),
                             out_dir / "coverage.png")
    return plots + ([coverage] if coverage else [])


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def _modes_md(doc: dict[str, Any]) -> list[str]:
    rows = [[str(i), _pm(m.get("frequency_hz"), m.get("frequency_std_hz")),
             _pm(m.get("damping_ratio"), m.get("damping_ratio_std"), ".3g"),
             _fmt(m.get("mpc"), ".3f"), _fmt(m.get("mac"), ".3f"), _human(m.get("model_mode"))]
            for i, m in enumerate(doc.get("modes", []), start=1)]
    lines = ["## Identified modes", ""]
    lines += _table(["#", "f [Hz]", "ζ", "MPC", "MAC", "model mode"], rows)
    missing = doc.get("not_observed", [])
    if missing:
        lines += ["", "Not observed: " + "; ".join(
            f"model mode {_human(m.get('model_mode'))} ({_fmt(m.get('frequency_hz'))} Hz): "
            f"{m.get('reason', '')}" for m in missing)]
    return lines


def _overall(value: Any) -> Any:
    """An FRF error given per FRF (``{..., "all": x}``) or as one number."""
    return value.get("all") if isinstance(value, dict) else value


def _update_md(doc: dict[str, Any]) -> list[str]:
    update = doc.get("update") or {}
    params = update.get("parameters", {})
    if not params:
        return ["## Model update", "", "No update."]
    rows = [[name, _fmt(p.get("initial")), _pm(p.get("value"), p.get("std")),
             _fmt(p["value"] / p["initial"], ".3f") if p.get("initial") and p.get("value") is not None else "-"]
            for name, p in params.items()]
    err = update.get("frf_error_db", {})
    lines = ["## Model update", ""] + _table(["parameter", "initial", "updated", "ratio"], rows)
    lines += ["", f"FRF error: {_fmt(_overall(err.get('before')), '.2f')} dB before, "
                  f"{_fmt(_overall(err.get('after')), '.2f')} dB after; "
                  f"{len(update.get('iterations', []))} iterations."]
    before = doc.get("model_modes", {}).get("before", [])
    after = doc.get("model_modes", {}).get("after", [])
    if before or after:
        n = max(len(before), len(after))
        get = lambda xs, i, k: xs[i].get(k) if i < len(xs) else None  # noqa: E731
        rows = [[str(i + 1), _fmt(get(before, i, "frequency_hz")), _fmt(get(after, i, "frequency_hz"))]
                for i in range(n)]
        lines += ["", "Model modes:", ""] + _table(["mode", "before [Hz]", "after [Hz]"], rows)
    return lines


def _margins_md(doc: dict[str, Any], settings: PipelineSettings) -> list[str]:
    lo, hi = settings.margins.band_hz
    band = f"{lo:g} Hz" if lo == hi else f"{lo:g}-{hi:g} Hz"
    rows = [[_fmt(m.get("frequency_hz")), _fmt(m.get("margin_hz"), ".3g"),
             _fmt(m.get("margin_ratio"), ".3f"), _fmt(m.get("side")), _fmt(m.get("clear")),
             str(m.get("statement", ""))] for m in doc.get("margins", [])]
    return ([f"## Resonance margins (operating {band}, required ratio "
             f"{settings.margins.required_ratio:g})", ""]
            + _table(["f [Hz]", "margin [Hz]", "ratio", "side", "clear", "statement"], rows))


def _inputs_md(doc: dict[str, Any]) -> list[str]:
    inputs = doc.get("inputs", {})
    lines = ["## Inputs", "", f"- setup: `{inputs.get('setup', '-')}`",
             f"- model: `{inputs.get('model', '-')}`"]
    for log in inputs.get("logs", []):
        lines.append(f"- log `{log.get('path')}` (sha256 {str(log.get('sha256', ''))[:12]}): "
                     + ", ".join(f"{s.get('topic')} {s.get('samples')} samples, "
                                 f"{s.get('gaps')} gaps" for s in log.get("streams", [])))
    return lines


def report_markdown(result: TestResult, settings: PipelineSettings, plots: list[Path],
                    cache_hit: bool = False) -> str:
    """The text of report.md (``plots`` are linked by file name, relative to the report)."""
    doc = result.document
    meta = doc.get("pipeline", {})
    lines = [f"# {meta.get('name', settings.pipeline.name)}: test report", "",
             f"Pipeline `{settings.path}`, hopperid {meta.get('hopperid_version', '-')}, "
             f"created {meta.get('created_utc', '-')}; result "
             f"{'reused from the cache' if cache_hit else 'computed'}.", "",
             f"**Verdict:** {doc.get('verdict', '-')}", ""]
    for section in (_inputs_md(doc), _modes_md(doc), _update_md(doc), _margins_md(doc, settings)):
        lines += section + [""]
    lines += ["## Plots", ""] + ([f"![{p.stem}]({p.name})" for p in plots] or ["Not drawn."]) + [""]
    warn = [*doc.get("warnings", []), *(w for w in result.warnings if w not in doc.get("warnings", []))]
    lines += ["## Warnings", ""] + ([f"- {w}" for w in warn] or ["None."])
    return "\n".join(lines) + "\n"


def write_report(result: TestResult, settings: PipelineSettings, out_dir: str | Path, *,
                 cache_hit: bool = False, plots: bool = True) -> tuple[Path, list[Path]]:
    """Draw the plots (if ``plots``) and write report.md into ``out_dir``; return (report, PNGs)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plots = make_plots(result, settings, out) if plots else []
    report = out / "report.md"
    report.write_text(report_markdown(result, settings, plots, cache_hit), encoding="utf-8")
    return report, plots


def plot_series(table: Any, kind: str, quantity: str, title: str, path: Path, *,
                relative: bool, flagged: set[str], limit: float | None = None) -> Path:
    """One line per item of ``kind``/``quantity`` over test order (flagged items bold)."""
    rows = table[(table["kind"] == kind) & (table["quantity"] == quantity)
                 & (table["status"] == "ok")]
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


def write_campaign_report(settings: PipelineSettings, records: Any, table: Any, trends: Any,
                          out_dir: str | Path) -> tuple[Path, list[Path]]:
    """campaign_report.md with the tests, failures, flagged trends and trend plots."""
    out = Path(out_dir)
    flagged = [t for t in trends if t.flagged]
    names = {t.item for t in flagged}
    plots = []
    for kind, quantity, relative, limit, title in (
            ("parameter", "value", True, None, "updated parameters (relative to their median)"),
            ("margin", "margin_ratio", False, settings.margins.required_ratio,
             "resonance margin ratios")):
        if ((table["kind"] == kind) & (table["status"] == "ok")).any():
            plots.append(plot_series(table, kind, quantity, title, out / f"trend_{kind}.png",
                                     relative=relative, flagged=names, limit=limit))
    rows = [[str(r.order), r.name, r.status, _fmt((r.document or {}).get("verdict")),
             r.error.replace("|", "/") or "-"] for r in records]
    lines = [f"# {settings.pipeline.name}: campaign report", "",
             f"{len(records)} tests, {sum(r.status != 'ok' for r in records)} failed.", "",
             "## Tests", ""] + _table(["order", "test", "status", "verdict", "error"], rows)
    lines += ["", "## Trends", ""] + ([f"- **{t.statement}**" for t in flagged] or
                                      ["No trend flagged."])
    lines += ["", "## Plots", ""] + [f"![{p.stem}]({p.name})" for p in plots]
    report = out / "campaign_report.md"
    report.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return report, plots
