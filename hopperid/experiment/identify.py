"""Logs -> FRFs -> modes, mapped onto the model's coordinates and paired with its modes.

Each test (a sweep log, a hammer log, ...) gets the FRF estimator that suits its
excitation and its own modal identification; the modes of several tests are then merged
(paired by frequency and shape, each taken from the test that determines it best) and
paired with the model's modes by MAC. Model modes that no test excites are reported as
not observed, with the reason; nothing is invented.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.forked import run_jobs
from hopperid.errors import HopperidError, IdentificationError, ModelFileError, SetupFileError
from hopperid.findings import NOTE, Finding, as_finding
from hopperid.memory import release_freed_heap
from hopperid.experiment.checks import check_variance, model_scale_warnings, sized_orders, \
    supported_orders, usable_band
from hopperid.frf import FrfEstimate
from hopperid.frf.impact import correct_exponential_window_poles
from hopperid.ingest import Recording, TestSetup
from hopperid.ingest.logcache import read_log_cached
from hopperid.modal.era import identify_era
from hopperid.modal.identify import identify_plscf
from hopperid.modal.indicators import mac, pair_modes
from hopperid.modal.peak import identify_peaks
from hopperid.modal.results import ModalResult, ModeEstimate
from hopperid.modal.shapes import shapes_to_coordinates
from hopperid.model import Model, Modes, assemble, build_basis, modal_analysis
from hopperid.model.lagrange import Basis, LinearModel
from hopperid.model.poles import pole_damping_ratio, pole_frequency_hz, pole_from_modal
from hopperid.measurement.frfs import stabilized_variance, test_frf
from hopperid.measurement.measurement import Measurement, measurement_from_recording
from hopperid.settings import DEFAULT_BAND_HZ, DEFAULT_ORDERS, METHODS


@dataclass(frozen=True)
class TestIdentification:
    """One test: its signals, FRF estimate and modal identification."""

    __test__ = False

    measurement: Measurement
    excitation: str
    frf: FrfEstimate
    modal: ModalResult
    coordinate_shapes: np.ndarray | None
    findings: tuple[Finding, ...]

    @property
    def warnings(self) -> tuple[str, ...]:
        """The findings as the user reads them."""
        return tuple(f.render() for f in self.findings)


@dataclass(frozen=True)
class MergedMode:
    """A mode merged over the tests that found it (not yet compared with the model).

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency ``|lambda| / 2 pi`` [Hz].
    damping_ratio : float
    frequency_std_hz, damping_ratio_std : float
        Standard deviations of the reported values (the refined fit's, see
        :func:`estimate_std`) [Hz], [-].
    order_spread_hz, order_spread_damping : float
        Spread over the stable orders of the stabilization diagram [Hz], [-].
    mpc, mpd : float
        Of the sensor shape [-], [deg].
    shape : ndarray, shape (n_dof,) or None
        Real shape on the model coordinates (None if the sensors cannot resolve them).
    tests : tuple of int
        Tests that found the mode; its values come from ``tests[0]``.
    test_frequencies_hz : tuple of float
        The frequency each of those tests found [Hz].
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_ratio_std: float
    order_spread_hz: float
    order_spread_damping: float
    mpc: float
    mpd: float
    shape: np.ndarray | None
    tests: tuple[int, ...]
    test_frequencies_hz: tuple[float, ...]


@dataclass(frozen=True)
class IdentifiedMode(MergedMode):
    """A merged mode and its pairing with the model (built complete by
    :func:`pair_with_model`).

    Attributes
    ----------
    model_mode : int or None
        Index of the paired model mode (ascending frequency), None when unpaired.
    mac : float
        MAC with that model mode (nan when unpaired).
    """

    model_mode: int | None
    mac: float


@dataclass(frozen=True)
class Identification:
    """Every test's identification, the merged modes and the comparison with the model."""

    tests: tuple[TestIdentification, ...]
    modes: tuple[IdentifiedMode, ...]
    not_observed: tuple[dict, ...]
    not_resolved: tuple[dict, ...]
    model_modes: Modes
    mac: np.ndarray
    method: str
    band_hz: tuple[float, float]
    warnings: tuple[str, ...]


# ------------------------------------------------------------------ modal identification

def _correct_window(mode: ModeEstimate, tau_s: float | None) -> ModeEstimate:
    if tau_s is None or not np.isfinite(tau_s):
        return mode
    pole = correct_exponential_window_poles(
        np.array([pole_from_modal(mode.frequency_hz, mode.damping_ratio)]), tau_s)[0]
    return dataclasses.replace(mode, frequency_hz=float(pole_frequency_hz(pole)),
                               damping_ratio=float(pole_damping_ratio(pole)))


def identify_frf(estimate: FrfEstimate, method: str, band_hz: tuple[float, float],
                 orders: Sequence[int] | None) -> ModalResult:
    """Modes of one FRF estimate, with the exponential window's damping removed; pLSCF's
    ``orders`` None are sized to the estimate (:func:`sized_orders`; its settings'
    ``orders_sized``)."""
    if method == "plscf":
        f = estimate.frequency_hz
        asked = sized_orders(f, estimate.H, band_hz) if orders is None else orders
        # H_variance is that of each of Re H and Im H; the modal stage takes E|dH|^2
        result = identify_plscf(f, estimate.H, band_hz=band_hz,
                                orders=supported_orders(f, band_hz, asked),
                                variance=2 * stabilized_variance(estimate))
        result = dataclasses.replace(result, settings={**result.settings,
                                                       "orders_sized": orders is None})
    elif method == "era":
        result = identify_era(estimate.frequency_hz, estimate.H, band_hz=band_hz)
    elif method == "peak":
        result = identify_peaks(estimate.frequency_hz, estimate.H, band_hz=band_hz,
                                frf_type="accelerance")
    else:
        raise IdentificationError(f"{method=} must be one of {', '.join(METHODS)}")
    tau = estimate.exponential_window_tau_s
    modes = tuple(_correct_window(m, tau) for m in result.modes)
    return dataclasses.replace(result, modes=modes)


def resolvable(t_map: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Mask of the coordinates that a sensor map ``t_map[channel, dof]`` resolves."""
    _, sv, vh = np.linalg.svd(t_map)
    rank = int(np.sum(sv > max(t_map.shape) * np.finfo(float).eps * sv[0] * 1e3))
    return np.sum(vh[rank:] ** 2, axis=0) <= tol


def coordinate_shapes(modal: ModalResult, m: Measurement, coordinates: Sequence[str]) -> np.ndarray:
    """Shapes of the identified modes on the model coordinates, ``shape[dof, mode]`` (real).

    An accelerometer reads ``(-omega^2 D + T) q``, so near mode r its shape is
    ``(D - T / omega_r^2) phi_r``; each mode is mapped through that matrix by least squares.
    Coordinates the sensors cannot resolve are NaN (a warning names them).
    """
    out = []
    for mode in modal.modes:
        omega2 = (2 * np.pi * mode.frequency_hz) ** 2
        t_map = m.sensors.displacement - m.sensors.tilt / omega2
        ok = resolvable(t_map)
        if not ok.any():
            raise IdentificationError("the sensors resolve none of the model coordinates")
        asked = [c for c, good in zip(coordinates, ok) if good]
        q = np.full(len(coordinates), np.nan)
        part = shapes_to_coordinates(mode.shape, t_map, asked, coordinates)[:, 0]
        part = part / part[np.argmax(np.abs(part))]
        q[ok] = part.real / np.linalg.norm(part.real)
        out.append(q)
    missing = [c for c, good in zip(coordinates, resolvable(m.sensors.displacement)) if not good]
    if missing:
        warnings.warn(f"{', '.join(m.sources)}: the sensors cannot resolve {', '.join(missing)}: "
                      "those shape entries are left out (NaN)", stacklevel=2)
    return np.array(out).T if out else np.zeros((len(coordinates), 0))


def identify_test(m: Measurement, coordinates: Sequence[str], *, method: str = "plscf",
                  band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                  orders: Sequence[int] | None = DEFAULT_ORDERS,
                  excitation: str = "auto") -> TestIdentification:
    """FRF estimate, modes and coordinate shapes of one test."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kind, estimate = test_frf(m, band_hz, excitation)
        if method == "plscf":
            check_variance(estimate, m, band_hz)
        modal = identify_frf(estimate, method, band_hz, orders)
    notes = [as_finding(w.message) for w in caught]
    try:
        shapes = coordinate_shapes(modal, m, coordinates)
    except IdentificationError as exc:
        notes.append(Finding(NOTE, f"{', '.join(m.sources)}: mode shapes not mapped onto the "
                                   f"model: {exc}"))
        shapes = None
    return TestIdentification(m, kind, estimate, modal, shapes, tuple(notes))


def estimate_std(mode: ModeEstimate) -> tuple[float, float]:
    """Standard deviations [Hz], [-] of a mode's reported values: those of the refined fit
    when the poles were refined, else the spread over stable orders."""
    if np.isfinite(mode.fit_frequency_std_hz):
        return mode.fit_frequency_std_hz, mode.fit_damping_ratio_std
    return mode.frequency_std_hz, mode.damping_ratio_std


@dataclass(frozen=True)
class QualityGate:
    """Limits beyond which an identified mode is reported as not resolved.

    Attributes
    ----------
    max_frequency_std : float
        Largest relative spread of the frequency over stable orders [-].
    max_damping_std : float
        Largest relative spread of the damping ratio [-].
    min_mpc : float
        Smallest modal phase collinearity of the shape [-].
    """

    max_frequency_std: float = 0.005
    max_damping_std: float = 0.3
    min_mpc: float = 0.8

    def reason(self, mode: ModeEstimate) -> str:
        """Why ``mode`` is not resolved ("" if it is)."""
        f_std, z_std = estimate_std(mode)
        df = f_std / mode.frequency_hz
        dz = z_std / max(mode.damping_ratio, 1e-12)
        why = []
        if df > self.max_frequency_std:
            why.append(f"frequency spread {100 * df:.2f} % > {100 * self.max_frequency_std:g} %")
        if dz > self.max_damping_std:
            why.append(f"damping spread {100 * dz:.0f} % > {100 * self.max_damping_std:g} %")
        if mode.mpc < self.min_mpc:
            why.append(f"MPC {mode.mpc:.2f} < {self.min_mpc:g}")
        return "; ".join(why)


def resolved_modes(tests: Sequence[TestIdentification], gate: QualityGate
                   ) -> tuple[set[tuple[int, int]], list[dict]]:
    """Split every test's modes into resolved ones and a list of unresolved candidates."""
    keep, unresolved = set(), []
    for t, test in enumerate(tests):
        for k, mode in enumerate(test.modal.modes):
            why = gate.reason(mode)
            if why:
                unresolved.append({"frequency_hz": mode.frequency_hz,
                                   "damping_ratio": mode.damping_ratio,
                                   "log": test.measurement.sources[0], "reason": why})
            else:
                keep.add((t, k))
    return keep, unresolved


def _candidates(tests: Sequence[TestIdentification]) -> list[tuple[int, int]]:
    """(test, mode) pairs, best-determined first (smallest relative damping spread)."""
    pairs = [(t, k) for t, test in enumerate(tests) for k in range(len(test.modal.modes))]

    def spread(pair: tuple[int, int]) -> float:
        mode = tests[pair[0]].modal.modes[pair[1]]
        rel = estimate_std(mode)[1] / max(mode.damping_ratio, 1e-9)
        return rel if np.isfinite(rel) else np.inf

    return sorted(pairs, key=spread)


def merge_tests(tests: Sequence[TestIdentification], frequency_tol: float = 0.02,
                min_mac: float = 0.8, keep: set[tuple[int, int]] | None = None
                ) -> list[MergedMode]:
    """Merge the modes of several tests: the same mode (frequency within ``frequency_tol``
    and, where shapes are known, MAC >= ``min_mac``) is reported once, from the test that
    determines it best (smallest relative spread of its damping over stable orders)."""
    merged: list[list[tuple[int, int]]] = []
    for t, k in _candidates(tests):
        if keep is not None and (t, k) not in keep:
            continue
        mode = tests[t].modal.modes[k]
        for group in merged:
            lead = tests[group[0][0]].modal.modes[group[0][1]]
            close = abs(mode.frequency_hz / lead.frequency_hz - 1) < frequency_tol
            if close and t not in [g[0] for g in group] and _same_shape(tests, group[0], (t, k), min_mac):
                group.append((t, k))
                break
        else:
            merged.append([(t, k)])
    out = [_merged_mode(tests, group) for group in merged]
    return sorted(out, key=lambda m: m.frequency_hz)


def _same_shape(tests, a: tuple[int, int], b: tuple[int, int], min_mac: float) -> bool:
    sa, sb = tests[a[0]].coordinate_shapes, tests[b[0]].coordinate_shapes
    if sa is None or sb is None:
        return True
    rows = np.isfinite(sa[:, a[1]]) & np.isfinite(sb[:, b[1]])
    return float(mac(sa[rows][:, [a[1]]], sb[rows][:, [b[1]]])[0, 0]) >= min_mac


def _merged_mode(tests, group: list[tuple[int, int]]) -> MergedMode:
    t, k = group[0]
    mode = tests[t].modal.modes[k]
    shapes = tests[t].coordinate_shapes
    f_std, z_std = estimate_std(mode)
    return MergedMode(
        mode.frequency_hz, mode.damping_ratio, float(f_std), float(z_std),
        float(mode.frequency_std_hz), float(mode.damping_ratio_std),
        mode.mpc, mode.mpd, None if shapes is None else shapes[:, k],
        tuple(u for u, _ in group), tuple(tests[u].modal.modes[j].frequency_hz for u, j in group))


def _excited(model_modes: Modes, tests: Sequence[TestIdentification], k: int) -> list[str]:
    """Names of the references that excite model mode k (relative participation > 1e-3)."""
    names = []
    for test in tests:
        q = test.measurement.input_vectors
        part = np.abs(model_modes.shapes.T @ q)             # (mode, input)
        rel = part / np.maximum(part.max(axis=0, keepdims=True), 1e-300)
        names += [n for n, r in zip(test.measurement.input_names, rel[k]) if r > 1e-3]
    return sorted(set(names))


def pair_with_model(modes: Sequence[MergedMode], model_modes: Modes,
                    tests: Sequence[TestIdentification], unresolved: Sequence[dict] = (),
                    min_mac: float = 0.5
                    ) -> tuple[list[IdentifiedMode], tuple[dict, ...], np.ndarray]:
    """Pair merged modes with model modes by MAC; explain the model modes not observed.

    Parameters
    ----------
    modes : sequence of MergedMode
        The modes merged over the tests (:func:`merge_tests`).
    model_modes : Modes
        The model's modes.
    tests : sequence of TestIdentification
        The tests (their inputs tell which model modes were excited).
    unresolved : sequence of dict
        Candidates the quality gate did not resolve (``frequency_hz``, ``log``, ``reason``).
    min_mac : float
        Least MAC [-] of a pair.

    Returns
    -------
    paired : list of IdentifiedMode
        Each merged mode with its model mode and MAC (None and nan when unpaired).
    not_observed : tuple of dict
        ``model_mode`` (0-based), ``frequency_hz`` and ``reason`` of each model mode no
        identified mode pairs with.
    mac : ndarray, shape (n_modes, n_model_modes)
        MAC of every identified mode with a shape against every model mode (nan rows
        for modes without one).
    """
    with_shape = [i for i, m in enumerate(modes) if m.shape is not None]
    mac_matrix = np.full((len(modes), len(model_modes.frequency_hz)), np.nan)
    pairs: dict[int, tuple[int, float]] = {}
    if with_shape:
        shapes = np.column_stack([modes[i].shape for i in with_shape])
        rows = np.all(np.isfinite(shapes), axis=1)       # coordinates every test resolves
        shapes, reference = shapes[rows], model_modes.shapes[rows]
        mac_matrix[with_shape] = mac(shapes, reference)
        pairing = pair_modes(shapes, reference, min_mac=min_mac)
        pairs = {with_shape[row]: (int(ref), float(value))
                 for row, ref, value in zip(pairing.identified, pairing.reference, pairing.mac)}
    paired = [_paired(m, *pairs.get(i, (None, float("nan")))) for i, m in enumerate(modes)]
    observed = {ref for ref, _ in pairs.values()}
    not_observed = tuple(_not_observed(k, paired, model_modes, tests, unresolved, min_mac)
                         for k in range(len(model_modes.frequency_hz)) if k not in observed)
    return paired, not_observed, mac_matrix


def _paired(mode: MergedMode, model_mode: int | None, value: float) -> IdentifiedMode:
    merged = {f.name: getattr(mode, f.name) for f in dataclasses.fields(MergedMode)}
    return IdentifiedMode(**merged, model_mode=model_mode, mac=value)


def _not_observed(k: int, paired: Sequence[IdentifiedMode], model_modes: Modes,
                  tests: Sequence[TestIdentification], unresolved: Sequence[dict],
                  min_mac: float) -> dict:
    """Why model mode ``k`` is not observed: ``model_mode``, ``frequency_hz``, ``reason``."""
    excited = _excited(model_modes, tests, k)
    f_k = model_modes.frequency_hz[k]
    near = sorted((u for u in unresolved if abs(u["frequency_hz"] / f_k - 1) < 0.15),
                  key=lambda u: abs(u["frequency_hz"] - f_k))
    unpaired = sorted((m for m in paired if m.model_mode is None
                       and abs(m.frequency_hz / f_k - 1) < 0.1),
                      key=lambda m: abs(m.frequency_hz - f_k))
    all_refs = ", ".join(sorted({n for t in tests for n in t.measurement.input_names}))
    if unpaired:
        why = ("its shape is not known on the model coordinates (too few sensors)"
               if unpaired[0].shape is None else f"its shape's MAC is below {min_mac:g}")
        reason = (f"a mode identified at {unpaired[0].frequency_hz:.3f} Hz may be this one "
                  f"but is not paired: {why}")
    elif not excited:
        reason = f"not excited by {all_refs}"
    elif near:
        reason = (f"excited by {', '.join(excited)} but not resolved: candidate at "
                  f"{near[0]['frequency_hz']:.2f} Hz in {near[0]['log']}: {near[0]['reason']}")
    else:
        reason = (f"excited by {', '.join(excited)} but not identified (too weak against "
                  "the noise, or not separated)")
    return {"model_mode": k, "frequency_hz": float(model_modes.frequency_hz[k]), "reason": reason}


@contextlib.contextmanager
def naming_the_log(sources: Sequence[str]) -> Iterator[None]:
    """Prefix any error raised inside with the log file(s) it came from (no traceback for
    a numerical failure on data too poor to identify: an :class:`IdentificationError`)."""
    where = ", ".join(map(str, sources)) or "recording"
    try:
        yield
    except (SetupFileError, ModelFileError):
        raise                           # they name their own file and key
    except HopperidError as exc:
        if all(str(p) in str(exc) for p in sources):
            raise
        raise type(exc)(f"{where}: {exc}") from None
    except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, IndexError) as exc:
        raise IdentificationError(f"{where}: cannot be identified: the data are too short or "
                                  f"too poorly excited ({type(exc).__name__}: {exc})") from None


def identify_logs(logs: Sequence[str | Path], setup: TestSetup, model: Model, *,
                  method: str = "plscf", band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                  orders: Sequence[int] | None = DEFAULT_ORDERS, time_base: str = "interpolate",
                  excitation: str = "auto", gate: QualityGate = QualityGate(),
                  workers: int = 1) -> Identification:
    """Identify the modes of a set of test logs (each log is one test).

    Reads each log (:func:`hopperid.ingest.logcache.read_log_cached`: decoded once, then
    from the cache beside it) and identifies it as :func:`identify_recordings` does.

    Parameters
    ----------
    logs : sequence of str or Path
        Log files (MCAP, CSV, Parquet), one test each.
    setup : TestSetup
        Topics, sensors and excitations (:func:`hopperid.ingest.load_setup`).
    model : Model
        The model whose modes the identified ones are paired with.
    method : {"plscf", "era", "peak"}
        Modal estimator of each test.
    band_hz : (float, float)
        Identification band [Hz].
    orders : sequence of int or None
        Model orders of the stabilization diagram; None: sized to each test's FRF
        (:func:`hopperid.experiment.checks.sized_orders`, as the CLI without ``--max-order``).
    time_base : {"interpolate", "strict"}
        Streams off one time base: put on one grid (band-limited, recorded) or refused.
    excitation : str
        "auto" (classified from the force) or one of ``EXCITATIONS``.
    gate : QualityGate
        Modes more uncertain than this are reported as not resolved, with the reason.
    workers : int
        Logs read and identified at once, in forked processes (each test is independent;
        the result is the same, and the warnings are re-issued here in log order). 1: one
        after the other, in this process.

    Returns
    -------
    Identification
        Per-test FRFs and modes, the merged modes paired with the model's, the notes.
    """
    ctx = _context(setup, model)
    options = _Options.of(method, band_hz, orders, time_base, excitation)
    tests = run_jobs([functools.partial(_read_and_identified, log, ctx, options) for log in logs],
                     workers=workers)
    return _combined(tests, ctx, gate, options)


def identify_recordings(recordings: Sequence[Recording], setup: TestSetup, model: Model, *,
                        method: str = "plscf", band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                        orders: Sequence[int] | None = DEFAULT_ORDERS, time_base: str = "interpolate",
                        excitation: str = "auto", gate: QualityGate = QualityGate()
                        ) -> Identification:
    """Identify the modes of a set of tests (one recording each).

    Parameters
    ----------
    recordings : sequence of Recording
    setup : TestSetup
    model : Model
        The model whose modes the identified ones are paired with.
    method : {"plscf", "era", "peak"}
    band_hz : (float, float)
        Identification band [Hz].
    orders : sequence of int or None
        Model orders of the stabilization diagram; None: sized to each test's FRF
        (:func:`hopperid.experiment.checks.sized_orders`, as the CLI without ``--max-order``).
    time_base : {"interpolate", "strict"}
        See :func:`~hopperid.measurement.measurement.measurement_from_recording`.
    excitation : str
        "auto" (classified from the force) or one of ``EXCITATIONS``.
    gate : QualityGate
        Modes more uncertain than this are reported as not resolved, with the reason.
    """
    ctx = _context(setup, model)
    options = _Options.of(method, band_hz, orders, time_base, excitation)
    return _combined([_identified(r, ctx, options) for r in recordings], ctx, gate, options)


@dataclass(frozen=True)
class _Options:
    method: str
    band_hz: tuple[float, float]
    orders: tuple[int, ...] | None
    time_base: str
    excitation: str

    @classmethod
    def of(cls, method: str, band_hz: Sequence[float], orders: Sequence[int] | None,
           time_base: str, excitation: str) -> _Options:
        """The options of :func:`identify_logs`' and :func:`identify_recordings`'
        arguments, the sequences as tuples."""
        return cls(method, tuple(band_hz), None if orders is None else tuple(orders),
                   time_base, excitation)


@dataclass(frozen=True)
class _Context:
    """The setup and model with what every test needs of the model."""

    setup: TestSetup
    model: Model
    basis: Basis
    lm: LinearModel
    model_modes: Modes


def _context(setup: TestSetup, model: Model) -> _Context:
    basis = build_basis(model)
    lm = assemble(model, basis)
    return _Context(setup, model, basis, lm, modal_analysis(lm))


def _identified(recording: Recording, ctx: _Context, o: _Options) -> TestIdentification:
    """One test: measurement, FRF, modes, shapes; its warnings screened against the model."""
    return _identified_measurement(_measured(recording, ctx, o), ctx, o)


def _measured(recording: Recording, ctx: _Context, o: _Options) -> Measurement:
    """The test's measurement (the recording is not needed after it)."""
    with naming_the_log(recording.sources):
        return measurement_from_recording(recording, ctx.setup, ctx.model, ctx.basis.chain,
                                          o.time_base)


def _identified_measurement(m: Measurement, ctx: _Context, o: _Options) -> TestIdentification:
    """FRF, modes and shapes of one measurement, its warnings screened against the model."""
    from hopperid.experiment.quality import screened_findings

    with naming_the_log(m.sources):
        band_hz = usable_band(m, o.band_hz)
        test = identify_test(m, ctx.basis.chain.coordinates, method=o.method, band_hz=band_hz,
                             orders=o.orders, excitation=o.excitation)
        return dataclasses.replace(test, findings=screened_findings(test.findings, m, test.frf,
                                                                    ctx.lm))


def _read_and_identified(log: str | Path, ctx: _Context, o: _Options) -> TestIdentification:
    """One test log read (through the decoded-log cache) and identified; the decoded log
    is released once its measurement is built (it would double the peak memory), and
    the heap's freed pages after each stage (:func:`hopperid.memory.release_freed_heap`)."""
    measurement = _measured(read_log_cached(log), ctx, o)
    release_freed_heap()
    test = _identified_measurement(measurement, ctx, o)
    release_freed_heap()
    return test


def _combined(tests: list[TestIdentification], ctx: _Context, gate: QualityGate,
              o: _Options) -> Identification:
    """The tests' modes merged and paired with the model's."""
    keep, unresolved = resolved_modes(tests, gate)
    merged = merge_tests(tests, keep=keep)
    paired, not_observed, mac_matrix = pair_with_model(merged, ctx.model_modes, tests, unresolved)
    pairs = [(m.frequency_hz, ctx.model_modes.frequency_hz[m.model_mode]) for m in paired
             if m.model_mode is not None]
    notes = tuple(w for t in tests for w in (*t.measurement.warnings, *t.warnings))
    notes += tuple(model_scale_warnings(pairs, ctx.model.source))
    return Identification(tuple(tests), tuple(paired), not_observed, tuple(unresolved),
                          ctx.model_modes, mac_matrix, o.method, o.band_hz, notes)


def identification_document(result: Identification) -> dict:
    """The JSON document of ``hopperid identify --json``.

    Mode numbers are 1-based (``model_mode`` 1 is the model's first mode), as in every
    output; the :class:`Identification` object holds 0-based indices.
    """
    return {
        "method": result.method, "band_hz": list(result.band_hz),
        "modes": mode_documents(result),
        "not_observed": [{**n, "model_mode": n["model_mode"] + 1} for n in result.not_observed],
        "not_resolved": list(result.not_resolved),
        "tests": [{"log": list(t.measurement.sources), "excitation": t.excitation,
                   "inputs": list(t.measurement.input_names), "estimator": t.frf.estimator,
                   "n_averages": t.frf.n_averages, "modes_found": len(t.modal.modes),
                   **_orders_used(t.modal.settings),
                   "rejected": [{"frequency_hz": r.frequency_hz, "reason": r.reason}
                                for r in t.modal.rejected]} for t in result.tests],
        "warnings": list(result.warnings),
    }


def _orders_used(settings: dict) -> dict:
    """A pLSCF test's model orders ``[lo, hi]`` and whether they were sized to its data."""
    if "orders_sized" not in settings:
        return {}
    return {"orders": [min(settings["orders"]), max(settings["orders"])],
            "orders_sized": settings["orders_sized"]}


def mode_documents(result) -> list[dict]:
    """The ``modes`` of the JSON documents: one dict per identified mode of ``result`` (an
    :class:`Identification`, or any result with ``modes``, ``model_modes`` and ``tests``
    whose ``measurement.sources`` name the logs), model modes numbered from 1."""
    coords = result.model_modes.coordinates
    return [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
             "frequency_std_hz": m.frequency_std_hz, "damping_ratio_std": m.damping_ratio_std,
             "order_spread_hz": m.order_spread_hz,
             "order_spread_damping": m.order_spread_damping,
             "mpc": m.mpc, "mpd_deg": m.mpd,
             "shape": None if m.shape is None else
             {c: (float(v) if np.isfinite(v) else None) for c, v in zip(coords, m.shape)},
             "model_mode": None if m.model_mode is None else m.model_mode + 1,
             "initial_model_frequency_hz": None if m.model_mode is None else
             float(result.model_modes.frequency_hz[m.model_mode]),
             "mac": None if np.isnan(m.mac) else m.mac,
             "tests": [str(result.tests[t].measurement.sources[0]) for t in m.tests]}
            for m in result.modes]
