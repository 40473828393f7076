"""Operational (output-only) identification of test logs: the modes of the running hopper
from its accelerometers alone, the machine's lines told apart, paired with the model.

Each log is one test: its accelerometer channels (no force stream is read,
:func:`~hopperid.measurement.measurement.measurement_from_recording` with
``output_only=True``) go to SSI-cov (:func:`hopperid.modal.ssi.identify_ssi_cov`) with the
known operating frequencies (``operating_hz``, else the model file's excitation
frequencies); the lines found are reported as :class:`~hopperid.modal.harmonics.Harmonic`
s, never as modes. FDD/EFDD (:func:`hopperid.modal.fdd.fdd_modes`) gives each mode a
second opinion (its frequency, damping and the MAC of its shape with SSI-cov's). The shapes are mapped onto the model's coordinates, gated, merged over
the tests and paired with the model's modes by MAC exactly as for FRF tests
(:mod:`hopperid.experiment.identify`). Output-only shapes carry no force scale: the modal
masses stay unknown.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.experiment.checks import usable_band
from hopperid.experiment.identify import (IdentifiedMode, QualityGate, _Context, _context,
                                          coordinate_shapes, merge_tests, mode_documents,
                                          naming_the_log, pair_with_model, resolved_modes)
from hopperid.forked import run_jobs
from hopperid.ingest import Recording, TestSetup
from hopperid.ingest.logcache import read_log_cached
from hopperid.measurement.measurement import Measurement, measurement_from_recording
from hopperid.modal.fdd import FddMode, fdd_modes
from hopperid.modal.harmonics import Harmonic
from hopperid.modal.results import ModalResult
from hopperid.modal.ssi import SsiSettings, identify_ssi_cov
from hopperid.model import Model, Modes
from hopperid.settings import DEFAULT_BAND_HZ

#: The test kind of every output-only test.
OPERATING = "operating (output-only)"
#: Quality gate of output-only modes: no force, so the heavily damped modes are less
#: determined than in an FRF test (a relative frequency std up to 3 %, damping 50 %).
OPERATIONAL_GATE = QualityGate(max_frequency_std=0.03, max_damping_std=0.5, min_mpc=0.8)


@dataclass(frozen=True)
class OperationalTest:
    """One output-only test: its signals, modes, lines, coordinate shapes and FDD's second
    opinion on each mode (``fdd[k]`` for ``modal.modes[k]``)."""

    __test__ = False

    measurement: Measurement
    modal: ModalResult
    harmonics: tuple[Harmonic, ...]
    coordinate_shapes: np.ndarray | None
    warnings: tuple[str, ...]
    fdd: tuple[FddMode, ...] = ()
    excitation: str = OPERATING


@dataclass(frozen=True)
class OperationalIdentification:
    """The output-only tests, the merged modes paired with the model's, and the lines.

    Attributes
    ----------
    tests : tuple of OperationalTest
    modes : tuple of IdentifiedMode
        Unscaled shapes: no modal mass is known.
    harmonics : tuple of Harmonic
        The lines of every test, ascending frequency (a line in several tests once, from
        the first).
    not_observed, not_resolved : tuple of dict
        As in :class:`~hopperid.experiment.identify.Identification`.
    model_modes : Modes
    mac : ndarray, shape (n_modes, n_model_modes)
    method : str
        ``"ssi-cov"``.
    band_hz : (float, float)
    operating_hz : tuple of float
        The known operating frequencies used [Hz].
    warnings : tuple of str
    """

    tests: tuple[OperationalTest, ...]
    modes: tuple[IdentifiedMode, ...]
    harmonics: tuple[Harmonic, ...]
    not_observed: tuple[dict, ...]
    not_resolved: tuple[dict, ...]
    model_modes: Modes
    mac: np.ndarray
    method: str
    band_hz: tuple[float, float]
    operating_hz: tuple[float, ...]
    warnings: tuple[str, ...]


def operating_frequencies(model: Model, given: Sequence[float] | None = None
                          ) -> tuple[float, ...]:
    """The known operating frequencies [Hz]: ``given`` (``--operating-hz``), else those of
    the model file's excitations (``frequency_hz`` > 0).

    Parameters
    ----------
    model : Model
        The model file (its ``[[excitation]]`` tables).
    given : sequence of float, optional
        Frequencies [Hz] that override the model's.
    """
    if given is not None:
        bad = [f for f in given if not f > 0]
        if bad:
            raise IdentificationError(f"operating_hz must be > 0 Hz, got {bad[0]!r}")
        return tuple(float(f) for f in given)
    return tuple(float(e.frequency_hz) for e in model.excitations if e.frequency_hz > 0)


def identify_operational_test(m: Measurement, coordinates: Sequence[str], *,
                              band_hz: tuple[float, float], operating_hz: Sequence[float] = (),
                              settings: SsiSettings = SsiSettings()) -> OperationalTest:
    """SSI-cov modes, lines and coordinate shapes of one output-only test.

    Parameters
    ----------
    m : Measurement
        The test's accelerometer channels (``inputs`` may be empty).
    coordinates : sequence of str
        The model's coordinates (shapes are mapped onto them where the sensors resolve
        them).
    band_hz : (float, float)
        Identification band [Hz].
    operating_hz : sequence of float
        Known operating frequencies [Hz].
    settings : SsiSettings
        SSI-cov orders, block rows, references, jackknife blocks.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = identify_ssi_cov(m.outputs, m.sample_rate_hz, band_hz=band_hz,
                                  settings=settings, operating_hz=operating_hz)
        modes = result.modal.modes
        second = fdd_modes(m.outputs - m.outputs.mean(axis=1, keepdims=True), m.sample_rate_hz,
                           [md.frequency_hz for md in modes], [md.shape for md in modes])
    notes = [str(w.message) for w in caught]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            shapes = coordinate_shapes(result.modal, m, coordinates)
        notes += [str(w.message) for w in caught]
    except IdentificationError as exc:
        notes.append(f"{', '.join(m.sources)}: mode shapes not mapped onto the model: {exc}")
        shapes = None
    return OperationalTest(m, result.modal, result.harmonics, shapes, tuple(notes), second)


@dataclass(frozen=True)
class _Options:
    band_hz: tuple[float, float]
    operating_hz: tuple[float, ...]
    time_base: str
    settings: SsiSettings


def _identified(recording: Recording, ctx: _Context, o: _Options) -> OperationalTest:
    with naming_the_log(recording.sources):
        m = measurement_from_recording(recording, ctx.setup, ctx.model, ctx.basis.chain,
                                       o.time_base, output_only=True)
        band_hz = usable_band(m, o.band_hz)   # the record's length, Nyquist, anti-alias
        return identify_operational_test(m, ctx.basis.chain.coordinates, band_hz=band_hz,
                                         operating_hz=o.operating_hz, settings=o.settings)


def _read_and_identified(log: str | Path, ctx: _Context, o: _Options) -> OperationalTest:
    return _identified(read_log_cached(log), ctx, o)


def identify_operational_logs(logs: Sequence[str | Path], setup: TestSetup, model: Model, *,
                              band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                              operating_hz: Sequence[float] | None = None,
                              time_base: str = "interpolate",
                              settings: SsiSettings = SsiSettings(),
                              gate: QualityGate = OPERATIONAL_GATE, workers: int = 1
                              ) -> OperationalIdentification:
    """Identify the modes of output-only test logs (one test each) and tell the lines apart.

    Parameters
    ----------
    logs : sequence of str or Path
        Log files (MCAP, CSV, Parquet); force streams, if any, are not read.
    setup : TestSetup
        The sensors.
    model : Model
        The model whose modes the identified ones are paired with.
    band_hz : (float, float)
        Identification band [Hz].
    operating_hz : sequence of float, optional
        Known operating frequencies [Hz]; None: the model file's excitation frequencies.
    time_base : {"interpolate", "strict"}
        Streams off one time base: put on one grid (band-limited, recorded) or refused.
    settings : SsiSettings
        SSI-cov settings.
    gate : QualityGate
        Modes more uncertain than this are reported as not resolved, with the reason.
    workers : int
        Logs read and identified at once in forked processes (1: in this process).
    """
    ctx = _context(setup, model)
    o = _Options(tuple(band_hz), operating_frequencies(model, operating_hz), time_base,
                 settings)
    tests = run_jobs([functools.partial(_read_and_identified, log, ctx, o) for log in logs],
                     workers=workers)
    return combined(tests, ctx.model_modes, gate, o.band_hz, o.operating_hz)


def identify_operational_recordings(recordings: Sequence[Recording], setup: TestSetup,
                                    model: Model, *, band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                                    operating_hz: Sequence[float] | None = None,
                                    time_base: str = "interpolate",
                                    settings: SsiSettings = SsiSettings(),
                                    gate: QualityGate = OPERATIONAL_GATE
                                    ) -> OperationalIdentification:
    """:func:`identify_operational_logs` on recordings already read."""
    ctx = _context(setup, model)
    o = _Options(tuple(band_hz), operating_frequencies(model, operating_hz), time_base,
                 settings)
    return combined([_identified(r, ctx, o) for r in recordings], ctx.model_modes, gate,
                    o.band_hz, o.operating_hz)


def combined(tests: Sequence[OperationalTest], model_modes: Modes, gate: QualityGate,
             band_hz: tuple[float, float], operating_hz: Sequence[float]
             ) -> OperationalIdentification:
    """The tests' modes gated, merged and paired with the model's; their lines merged."""
    keep, unresolved = resolved_modes(tests, gate)
    merged = merge_tests(tests, keep=keep)
    paired, _, mac_matrix = pair_with_model(merged, model_modes, (), unresolved)
    observed = {m.model_mode for m in paired if m.model_mode is not None}
    not_observed = tuple(_not_observed(k, paired, model_modes, unresolved)
                         for k in range(len(model_modes.frequency_hz)) if k not in observed)
    notes = tuple(w for t in tests for w in (*t.measurement.warnings, *t.warnings))
    return OperationalIdentification(tuple(tests), tuple(paired), merged_harmonics(tests),
                                     not_observed, tuple(unresolved), model_modes, mac_matrix,
                                     "ssi-cov", tuple(band_hz), tuple(operating_hz), notes)


def merged_harmonics(tests: Sequence[OperationalTest], tol: float = 0.003
                     ) -> tuple[Harmonic, ...]:
    """Every test's lines, one per frequency (within ``tol`` relative), ascending."""
    out: list[Harmonic] = []
    for test in tests:
        for h in test.harmonics:
            if not any(abs(h.frequency_hz / g.frequency_hz - 1) < tol for g in out):
                out.append(h)
    return tuple(sorted(out, key=lambda h: h.frequency_hz))


def _not_observed(k: int, paired: Sequence[IdentifiedMode], model_modes: Modes,
                  unresolved: Sequence[dict]) -> dict:
    """Why model mode ``k`` is not among the output-only modes."""
    f_k = float(model_modes.frequency_hz[k])
    unpaired = sorted((m for m in paired if m.model_mode is None
                       and abs(m.frequency_hz / f_k - 1) < 0.1),
                      key=lambda m: abs(m.frequency_hz - f_k))
    near = sorted((u for u in unresolved if abs(u["frequency_hz"] / f_k - 1) < 0.15),
                  key=lambda u: abs(u["frequency_hz"] - f_k))
    if unpaired:
        reason = (f"a mode identified at {unpaired[0].frequency_hz:.3f} Hz may be this one but "
                  "is not paired: its shape is unknown on the model coordinates or its MAC "
                  "is too low")
    elif near:
        reason = (f"not resolved: candidate at {near[0]['frequency_hz']:.2f} Hz in "
                  f"{near[0]['log']}: {near[0]['reason']}")
    else:
        reason = ("not identified from the responses (too weakly excited by the operating "
                  "forces, or not separated from its neighbours)")
    return {"model_mode": k, "frequency_hz": f_k, "reason": reason}


@dataclass(frozen=True)
class LogOutline:
    """What :func:`output_only_test` reads of a recording: its ``sources`` and ``topics``."""

    sources: tuple[str, ...]
    topics: tuple[str, ...]


def log_outline(recording: Recording) -> LogOutline:
    """The sources and topics of ``recording``, without its samples."""
    return LogOutline(tuple(recording.sources), tuple(recording.topics))


def missing_excitation(recording: Recording | LogOutline, setup: TestSetup) -> bool:
    """Whether ``recording`` holds none of the setup's excitation streams (an output-only
    test, identified as one automatically)."""
    return not any(e.topic in recording.topics for e in setup.excitations)


def output_only_test(recordings: Sequence[Recording | LogOutline], setup: TestSetup,
                     wanted: bool | None = None, *, ask: str = "--output-only"
                     ) -> tuple[bool, str]:
    """Whether a test is identified output-only, and the note that says it was so decided.

    Parameters
    ----------
    recordings : sequence of Recording or LogOutline
        The test's logs, read (or their :func:`log_outline`).
    setup : TestSetup
        Its excitations name the force streams.
    wanted : bool or None
        True or False: as told (the note is ""); None: automatic, output-only (said in
        the note) when the setup has no excitation or no recording holds an excitation
        stream of it.
    ask : str
        How the user asks for output-only (named in the error).

    Raises
    ------
    IdentificationError
        Automatic, and some recordings hold an excitation stream and some do not (they are
        named, and how to identify them all from their responses).
    """
    if wanted is not None:
        return bool(wanted), ""
    if not setup.excitations:
        return True, ("the setup lists no excitation: identified output-only (SSI-cov on the "
                      "accelerometers)")
    bare = [s for r in recordings if missing_excitation(r, setup) for s in r.sources]
    if bare and len(bare) < sum(len(r.sources) for r in recordings):
        raise IdentificationError(
            f"identify: {', '.join(map(str, bare))} hold no excitation stream of the setup, "
            f"the other logs do: give {ask} to identify every log from its responses "
            "alone, or identify them apart")
    if not bare:
        return False, ""
    listed = ", ".join(f"{e.name} ({e.topic})" for e in setup.excitations)
    return True, (f"no excitation stream ({listed}) in {', '.join(map(str, bare))}: "
                  "identified output-only (SSI-cov on the accelerometers)")


def harmonic_documents(harmonics: Sequence[Harmonic]) -> list[dict]:
    """The ``harmonics`` of the JSON document (plain numbers, nan as None)."""
    def plain(v):
        return None if isinstance(v, float) and not np.isfinite(v) else v

    return [{k: plain(v) for k, v in dataclasses.asdict(h).items()} for h in harmonics]


def fdd_document(mode: FddMode) -> dict:
    """FDD's second opinion on one mode: frequency [Hz], EFDD damping, MAC with SSI-cov."""
    def plain(v: float) -> float | None:
        return float(v) if np.isfinite(v) else None

    return {"frequency_hz": plain(mode.frequency_hz), "damping_ratio": plain(mode.damping_ratio),
            "mac": plain(mode.mac), "bell_lines": mode.bell_lines,
            "singular_value": mode.singular_index + 1}


def operational_document(result: OperationalIdentification) -> dict:
    """The JSON document of ``hopperid identify --output-only --json``: the modes (as for
    FRF tests, unscaled shapes), the ``harmonics`` apart, the tests and the notes."""
    return {
        "method": result.method, "output_only": True, "band_hz": list(result.band_hz),
        "operating_hz": list(result.operating_hz),
        "modes": mode_documents(result),
        "harmonics": harmonic_documents(result.harmonics),
        "not_observed": [{**n, "model_mode": n["model_mode"] + 1} for n in result.not_observed],
        "not_resolved": list(result.not_resolved),
        "mass_scale": "undetermined: output-only shapes carry no force scale",
        "tests": [{"log": list(t.measurement.sources), "excitation": t.excitation,
                   "channels": list(t.measurement.channel_names),
                   "modes_found": len(t.modal.modes),
                   "harmonics_hz": [h.frequency_hz for h in t.harmonics],
                   "settings": {k: v for k, v in t.modal.settings.items()
                                if k in ("block_rows", "blocks", "lines_removed_hz")},
                   "rejected": [{"frequency_hz": r.frequency_hz, "reason": r.reason}
                                for r in t.modal.rejected if r.n_stable > 1],
                   "rejected_single_poles": sum(r.n_stable <= 1 for r in t.modal.rejected),
                   "fdd": [{"ssi_frequency_hz": m.frequency_hz, **fdd_document(d)}
                           for m, d in zip(t.modal.modes, t.fdd)]}
                  for t in result.tests],
        "warnings": list(result.warnings),
    }
