"""``hopperid identify FILE.uff ...``: modes of measured FRFs from universal files.

Without a setup: pLSCF with automatic selection on the files' FRFs, shapes at the measured
node/directions, no model. With ``--setup`` (and optionally ``--model``): each file node
``k`` is the setup's k-th sensor (1-based, the numbering :mod:`hopperid.exchange.write`
uses), each direction ``+-1/2/3`` the hopper axis ``+-x/y/z`` at that sensor; the shapes
are then mapped onto the model coordinates and paired with the model's modes by MAC, and
the files' FRF level is compared with the model's (:func:`level_check`: a unit label wrong
by a factor is warned, as a force in the wrong unit is for test logs).
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hopperid.errors import IdentificationError, LogFormatError, SetupFileError
from hopperid.experiment.checks import band_lines, model_scale_warnings
from hopperid.experiment.quality import expected_lines, level_ratio, scale_finding
from hopperid.exchange.functions import FrfSet, frf_set
from hopperid.exchange.files import UFF_SUFFIXES, is_uff  # noqa: F401 (re-exported)
from hopperid.exchange.identify import FrfModes, identify_frf_set
from hopperid.exchange.read import Dof, read_uff
from hopperid.exchange.results import EXCITATION_NODE
from hopperid.findings import warn_finding
from hopperid.ingest import TestSetup
from hopperid.measurement.measurement import declared_direction, input_vector
from hopperid.modal.indicators import pair_modes
from hopperid.model import Model, Modes, assemble, build_basis, modal_analysis
from hopperid.model.kinematics import Chain
from hopperid.model.lagrange import LinearModel
from hopperid.model.response import FRF_POWER, convert_frf
from hopperid.model.sensors import AccelerometerMap, accelerometer_map, specific_force_frf, \
    stack_maps

@dataclass(frozen=True)
class _SensorView:
    """What :func:`hopperid.experiment.identify.coordinate_shapes` reads of a measurement."""

    sensors: AccelerometerMap
    sources: tuple[str, ...]


@dataclass(frozen=True)
class LevelCheck:
    """The files' FRF level against the model's at the same DOFs (:func:`level_check`).

    Attributes
    ----------
    ratio : float
        Measured over model level (:func:`hopperid.experiment.quality.level_ratio`); nan
        when the check was not made.
    reason : str
        Why it was not made ("" when it was).
    references : tuple of str
        The file references compared (labels, ``"301+X"``).
    not_used : tuple of (str, str)
        The file references left out, and why.
    """

    ratio: float = float("nan")
    reason: str = ""
    references: tuple[str, ...] = ()
    not_used: tuple[tuple[str, str], ...] = ()


#: Without a setup nothing places the files' DOFs on a model.
NO_SETUP = LevelCheck(reason="no --setup: the files' DOFs are not placed on a model")
#: A model whose modes are far from the identified ones has its FRF level elsewhere too.
OFF_SCALE = LevelCheck(reason="the model's modes are far from the identified ones (warned): "
                              "its FRF level is no measure of the files' units")


@dataclass(frozen=True, eq=False)
class UffIdentification:
    """Modes of universal-file FRFs, and (with a setup) their pairing with the model.

    Attributes
    ----------
    files : tuple of str
    modes : FrfModes
    model_modes : Modes or None
    coordinate_shapes : ndarray (n_dof, n_modes) or None
    model_mode : tuple of (int or None)
        Paired model mode of each identified mode (0-based), None when unpaired.
    mac : tuple of float
    not_observed : tuple of dict
    level_check : LevelCheck
        The files' FRF level against the model's (:data:`NO_SETUP` without a setup).
    """

    files: tuple[str, ...]
    modes: FrfModes
    model_modes: Modes | None = None
    coordinate_shapes: np.ndarray | None = None
    model_mode: tuple[int | None, ...] = ()
    mac: tuple[float, ...] = ()
    not_observed: tuple[dict, ...] = ()
    level_check: LevelCheck = NO_SETUP


#: ID line 1 of the model FRFs hopperid writes into results.uff (left out when identifying).
MODEL_FRF_PREFIXES = ("model ", "initial model ", "updated model ")
#: ID line 1 of a results.uff FRF: "<what> test <key> <response>/<reference>".
_TEST_OF = re.compile(r"(?:^| )test (?P<key>\S+)(?: |$)")


def _test_key(description: str) -> str | None:
    found = _TEST_OF.search(description)
    return found["key"] if found else None


def _of_test(functions: list, test: str | None, paths: Sequence[str | Path]) -> list:
    """The functions of one test of a results.uff: ``test``, or the only one there is."""
    keys = list(dict.fromkeys(k for k in map(_test_key, (f.description for f in functions)) if k))
    if test is None:
        if len(keys) > 1:
            raise LogFormatError(f"{', '.join(map(str, paths))}: holds the FRFs of "
                                 f"{len(keys)} tests ({', '.join(keys)}); pick one with --test")
        return functions
    if test not in keys:
        raise LogFormatError(f"{', '.join(map(str, paths))}: no test {test!r} (tests: "
                             f"{', '.join(keys) or 'none named'})")
    return [f for f in functions if _test_key(f.description) == test]


def read_frf_files(paths: Sequence[str | Path], test: str | None = None) -> FrfSet:
    """The measured FRFs of one or more universal files as one set (roving sets merge).

    Model FRFs that hopperid wrote into a results.uff (ID line 1 "model ...", "initial
    model ..." or "updated model ...") are left out and counted in
    ``estimate.settings["model_frfs_left_out"]``; of a results.uff with several tests
    (ID line 1 "... test KEY ..."), ``test`` picks one (required then).
    """
    functions = [fn for p in paths for fn in read_uff(p).functions]
    measured = [fn for fn in functions if not fn.description.startswith(MODEL_FRF_PREFIXES)]
    measured = _of_test(measured, test, paths)
    found = frf_set(measured)
    left_out = len(functions) - len(measured)
    if not left_out:
        return found
    settings = {**found.estimate.settings, "model_frfs_left_out": left_out}
    return dataclasses.replace(found, estimate=dataclasses.replace(found.estimate,
                                                                   settings=settings))


def dof_sensors(dofs: Sequence[Dof], setup: TestSetup, model: Model, chain) -> AccelerometerMap:
    """Model map of each file DOF: node k = the setup's k-th sensor, direction = axis."""
    rows = []
    for dof in dofs:
        if not 1 <= dof.node <= len(setup.sensors) or abs(dof.direction) not in (1, 2, 3):
            raise SetupFileError(
                f"{setup.path}: file DOF {dof.label} has no sensor: nodes 1..{len(setup.sensors)} "
                "are the setup's sensors in order, directions +-1/2/3 the hopper axes")
        s = setup.sensors[dof.node - 1]
        axis = ("-" if dof.direction < 0 else "") + "xyz"[abs(dof.direction) - 1]
        rows.append(accelerometer_map(chain, s.body, s.position_m, [axis], model.gravity_m_s2))
    return stack_maps(rows)


def reference_vector(ref: Dof, setup: TestSetup, model: Model, chain: Chain
                     ) -> tuple[np.ndarray | None, str]:
    """Generalized force of 1 N at a file reference, or None and why it has none.

    Node ``301 + j`` is the setup's excitation ``j`` (0-based, as
    :func:`hopperid.exchange.results.reference_dofs` writes it): a dof force, or a point
    force along its one declared axis (:func:`~hopperid.measurement.measurement.input_vector`).
    A force vector's direction comes from its record and is not in the file: no guess."""
    j = ref.node - EXCITATION_NODE
    if not 0 <= j < len(setup.excitations):
        last = EXCITATION_NODE + len(setup.excitations) - 1
        return None, (f"node {ref.node} is none of the setup's excitations (nodes "
                      f"{EXCITATION_NODE}..{last})")
    exc = setup.excitations[j]
    direction = None if exc.dof else declared_direction(exc)
    if not exc.dof and direction is None:
        return None, (f"excitation {exc.name!r} is a force vector: its direction comes from "
                      "the record, the file does not give it")
    axis = None if direction is None else int(np.argmax(direction))
    if axis is not None and abs(ref.direction) != axis + 1:
        return None, (f"excitation {exc.name!r} acts along {'XYZ'[axis]}, the file's "
                      f"reference is {ref.label}")
    try:
        return input_vector(exc, model, chain, direction), ""
    except SetupFileError as error:
        return None, str(error)


#: Unit mistakes a universal file's level ratio points to: (ratio, what).
_LABEL_GUESSES = ((1000.0, "kN labelled N"), (1e-3, "mN labelled N"), (4.448, "lbf labelled N"),
                  (9.80665, "(m/s^2)/N labelled g/N, or kgf labelled N"),
                  (1 / 9.80665, "g/N labelled (m/s^2)/N"))


def level_check(frfs: FrfSet, band_hz: tuple[float, float], setup: TestSetup, model: Model,
                chain: Chain, lm: LinearModel) -> LevelCheck:
    """The files' FRF level over the model's at the same response and reference DOFs.

    As for a test log (:func:`hopperid.experiment.quality.frf_level_ratio`): per channel
    the RMS ratio over the lines of ``band_hz`` [Hz] where the model expects a response,
    the median over the channels; the files' FRFs as accelerance. The references that map
    to no excitation (:func:`reference_vector`) are left out; with none left, or responses
    off the setup's sensors, the check is not made and the reason says why.
    """
    if frfs.frf_type not in FRF_POWER:
        return LevelCheck(reason=f"the FRFs are {frfs.unit}, not accelerance, mobility or "
                                 "receptance")
    try:
        sensors = dof_sensors(frfs.responses, setup, model, chain)
    except SetupFileError as exc:
        return LevelCheck(reason=f"the responses are not the setup's sensors: {exc}")
    found = [reference_vector(ref, setup, model, chain) for ref in frfs.references]
    used = [k for k, (vector, _) in enumerate(found) if vector is not None]
    not_used = tuple((frfs.references[k].label, why) for k, (v, why) in enumerate(found)
                     if v is None)
    if not used:
        return LevelCheck(reason="no reference maps to an excitation of the setup ("
                          + "; ".join(f"{ref}: {why}" for ref, why in not_used) + ")",
                          not_used=not_used)
    f = frfs.estimate.frequency_hz
    lines = band_lines(f, band_hz) & (f > 0)
    h = convert_frf(frfs.estimate.H[:, used][:, :, lines], f[lines], frfs.frf_type, "accelerance")
    h_model = specific_force_frf(lm, f[lines], np.column_stack([found[k][0] for k in used]),
                                 sensors)
    ratio = level_ratio(h, h_model, expected_lines(h_model))
    labels = tuple(frfs.references[k].label for k in used)
    if not np.isfinite(ratio):
        return LevelCheck(reason="the model expects no response at these DOFs in the band",
                          references=labels, not_used=not_used)
    return LevelCheck(ratio, "", labels, not_used)


def warn_level(check: LevelCheck, files: Sequence[str]) -> None:
    """A :data:`~hopperid.findings.FORCE_SCALE` warning when the files' level is 2x the
    model's or more, either way (:func:`hopperid.experiment.quality.scale_finding`)."""
    found = scale_finding(check.ratio, ", ".join(files), _LABEL_GUESSES,
                          "the files' unit label")
    if found is not None:
        warn_finding(found, stacklevel=3)


def identify_uff(paths: Sequence[str | Path], *, band_hz: tuple[float, float] | None = None,
                 orders: Sequence[int] | None = None, setup: TestSetup | None = None,
                 model: Model | None = None, test: str | None = None) -> UffIdentification:
    """Identify the modes of the FRFs in universal files; pair them when given a setup.

    Parameters
    ----------
    paths : sequence of path
    band_hz : (float, float), optional
        [Hz]; default the files' whole band above 0 Hz.
    orders : sequence of int, optional
        Default: see :func:`hopperid.exchange.identify.identify_frf_set`.
    setup : TestSetup, optional
    model : Model, optional
        Needs ``setup`` (default the setup's model).
    test : str, optional
        The test of a results.uff that holds several (see :func:`read_frf_files`).
    """
    files = tuple(str(p) for p in paths)
    frfs = read_frf_files(paths, test)
    try:
        found = identify_frf_set(frfs, band_hz=band_hz, orders=orders)
    except IdentificationError as exc:      # name the files the data came from
        raise IdentificationError(f"{', '.join(files)}: {exc}") from None
    if setup is None:
        return UffIdentification(files, found)
    from hopperid.experiment.identify import coordinate_shapes

    basis = build_basis(model)
    lm = assemble(model, basis)
    model_modes = modal_analysis(lm)
    sensors = dof_sensors(found.shape_dofs, setup, model, basis.chain)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # unresolved coordinates are NaN, reported
        shapes = coordinate_shapes(found.modal, _SensorView(sensors, files),
                                   basis.chain.coordinates)
    paired, macs, not_observed = _pair(shapes, model_modes)
    pairs = [(m.frequency_hz, model_modes.frequency_hz[k])
             for m, k in zip(found.modal.modes, paired) if k is not None]
    off_scale = model_scale_warnings(pairs, model.source)
    for text in off_scale:
        warnings.warn(f"{', '.join(files)}: {text}", stacklevel=2)
    level = OFF_SCALE if off_scale else \
        level_check(frfs, found.band_hz, setup, model, basis.chain, lm)
    warn_level(level, files)
    return UffIdentification(files, found, model_modes, shapes, paired, macs, not_observed,
                             level)


def _pair(shapes: np.ndarray, model_modes: Modes, min_mac: float = 0.5):
    n = shapes.shape[1]
    paired: list[int | None] = [None] * n
    macs = [float("nan")] * n
    rows = np.all(np.isfinite(shapes), axis=1)
    if n and rows.any():
        pairing = pair_modes(shapes[rows], model_modes.shapes[rows], min_mac=min_mac)
        for i, ref, value in zip(pairing.identified, pairing.reference, pairing.mac):
            paired[int(i)], macs[int(i)] = int(ref), float(value)
    not_observed = tuple(
        {"model_mode": k + 1, "frequency_hz": float(model_modes.frequency_hz[k]),
         "reason": "no identified mode pairs with it (MAC >= 0.5)"}
        for k in range(model_modes.frequency_hz.size) if k not in paired)
    return tuple(paired), tuple(macs), not_observed


def uff_mode_documents(modes: Sequence, dofs: Sequence[Dof], model_modes: Modes | None,
                   model_mode: Sequence[int | None], macs: Sequence[float]) -> list[dict]:
    """One dict per mode (``ModeEstimate``): values, the fit's std, shape at ``dofs``, and
    (with ``model_modes``) the paired model mode (1-based) and MAC."""
    out = []
    for k, m in enumerate(modes):
        doc = {"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
               "frequency_std_hz": _finite(m.fit_frequency_std_hz),
               "damping_ratio_std": _finite(m.fit_damping_ratio_std),
               "mpc": m.mpc, "mpd_deg": m.mpd,
               "shape": {d.label: [float(v.real), float(v.imag)]
                         for d, v in zip(dofs, m.shape)}}
        if model_modes is not None:
            ref = model_mode[k]
            doc.update(model_mode=None if ref is None else ref + 1, mac=_finite(macs[k]),
                       initial_model_frequency_hz=None if ref is None
                       else float(model_modes.frequency_hz[ref]))
        out.append(doc)
    return out


def uff_document(result: UffIdentification) -> dict:
    """The JSON document of ``hopperid identify FILE.uff --json``."""
    modes = uff_mode_documents(result.modes.modal.modes, result.modes.shape_dofs,
                           result.model_modes, result.model_mode, result.mac)
    frf = result.modes.frf
    return {"files": list(result.files), "method": result.modes.modal.settings.get("method"),
            "band_hz": list(result.modes.band_hz),
            "orders": [min(result.modes.modal.settings["orders"]),
                       max(result.modes.modal.settings["orders"])],
            "frf_type": frf.frf_type, "unit": frf.unit,
            "responses": [d.label for d in frf.responses],
            "references": [d.label for d in frf.references],
            "reciprocal": result.modes.reciprocal, "modes": modes,
            "not_observed": list(result.not_observed),
            "level_check": level_document(result.level_check),
            "rejected": [{"frequency_hz": r.frequency_hz, "reason": r.reason}
                         for r in result.modes.modal.rejected]}


def level_document(check: LevelCheck) -> dict:
    """The ``level_check`` entry of the JSON document: the ratio (null when not made), the
    reason it was not made, the references compared and those left out."""
    return {"ratio": _finite(check.ratio), "reason": check.reason or None,
            "references": list(check.references),
            "not_used": [{"reference": ref, "reason": why} for ref, why in check.not_used]}


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


