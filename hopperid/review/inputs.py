"""What the review shows, as plain data: frozen dataclasses of arrays and names.

No stage object is needed to build a :class:`ReviewInputs`; the pipeline fills it from the
stage results (see :mod:`hopperid.review.build` for the constructors from ingest and
model objects). Every array follows ``docs/conventions.md``: signals are
``values[channel, sample]``, FRFs ``H[output, input, frequency]``, shapes
``shapes[dof, mode]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.errors import SignalError


def _array(a: object, dtype: type = float) -> np.ndarray:
    view = np.array(a, dtype=dtype)
    view.setflags(write=False)
    return view


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise SignalError(message)


@dataclass(frozen=True)
class StreamTrace:
    """One raw stream as it will be plotted.

    Attributes
    ----------
    log : str
        Label of the log it came from (one entity group per log).
    topic : str
    time_s : ndarray, shape (samples,)
        Time since ``time_origin_s`` [s] (the ``time`` timeline).
    channels, units : tuple of str
    values : ndarray, shape (channels, samples)
        Raw values as logged.
    gap_index : ndarray of int, shape (gaps,)
        Index of the first sample after each gap.
    gap_missing : ndarray of int, shape (gaps,)
        Samples missing in each gap.
    clipped_index : tuple of ndarray of int
        Clipped sample indices, one array per channel.
    time_origin_s : float
        Absolute time of ``time_s = 0`` [s since the Unix epoch, or the log's clock].
    """

    log: str
    topic: str
    time_s: np.ndarray
    channels: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    gap_index: np.ndarray
    gap_missing: np.ndarray
    clipped_index: tuple[np.ndarray, ...]
    time_origin_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("time_s", "values"):
            object.__setattr__(self, name, _array(getattr(self, name)))
        for name in ("gap_index", "gap_missing"):
            object.__setattr__(self, name, _array(getattr(self, name), np.int64).reshape(-1))
        object.__setattr__(self, "clipped_index", tuple(_array(c, np.int64).reshape(-1) for c in self.clipped_index))
        n, k = self.time_s.shape[0], len(self.channels)
        _check(self.values.shape == (k, n), f"{self.topic}: values {self.values.shape} != {k} channels x {n} samples")
        _check(len(self.units) == k, f"{self.topic}: {len(self.units)} units for {k} channels")
        _check(len(self.clipped_index) == k, f"{self.topic}: clipped_index needs one array per channel ({k})")
        _check(self.gap_index.shape == self.gap_missing.shape, f"{self.topic}: gap_index and gap_missing differ in length")
        _check(bool(np.all((self.gap_index >= 0) & (self.gap_index < max(n, 1)))), f"{self.topic}: gap_index out of range")


@dataclass(frozen=True)
class FrfReview:
    """Measured FRFs with the model's, initial and updated.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_f,)
    measured : ndarray, complex, shape (n_out, n_in, n_f)
    coherence : ndarray, shape (n_out, n_in, n_f)
        Ordinary (or multiple) coherence of the estimate, 0..1.
    outputs, inputs : tuple of str
        Output channel and excitation names.
    unit : str
        FRF unit, e.g. ``"m/(N s^2)"`` (magnitudes are dB re 1 of it).
    model_initial, model_updated : ndarray, complex, shape (n_out, n_in, n_f), or None
    """

    frequency_hz: np.ndarray
    measured: np.ndarray
    coherence: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    unit: str = ""
    model_initial: np.ndarray | None = None
    model_updated: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_hz", _array(self.frequency_hz))
        object.__setattr__(self, "coherence", _array(self.coherence))
        shape = (len(self.outputs), len(self.inputs), self.frequency_hz.shape[0])
        for name in ("measured", "model_initial", "model_updated"):
            h = getattr(self, name)
            if h is not None:
                object.__setattr__(self, name, _array(h, complex))
                _check(getattr(self, name).shape == shape, f"FRF {name} {np.shape(h)} != (outputs, inputs, f) {shape}")
        _check(self.coherence.shape == shape, f"FRF coherence {self.coherence.shape} != {shape}")


@dataclass(frozen=True)
class StabilizationReview:
    """A stabilization diagram: poles per model order and the poles selected.

    Attributes
    ----------
    orders : ndarray of int, shape (n_orders,)
    frequency_hz, damping_ratio : tuple of ndarray
        Poles found at each order [Hz], [-].
    stable : tuple of ndarray of bool
        Whether each pole is stable (frequency, damping and shape) against the order below.
    selected_hz : ndarray, shape (n_selected,)
        Frequencies of the selected poles [Hz].
    """

    orders: np.ndarray
    frequency_hz: tuple[np.ndarray, ...]
    damping_ratio: tuple[np.ndarray, ...]
    stable: tuple[np.ndarray, ...]
    selected_hz: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "orders", _array(self.orders, np.int64).reshape(-1))
        object.__setattr__(self, "selected_hz", _array(self.selected_hz).reshape(-1))
        for name, dtype in (("frequency_hz", float), ("damping_ratio", float), ("stable", bool)):
            object.__setattr__(self, name, tuple(_array(a, dtype).reshape(-1) for a in getattr(self, name)))
            _check(len(getattr(self, name)) == self.orders.size, f"stabilization {name}: one array per order")
        for k, f in enumerate(self.frequency_hz):
            _check(f.shape == self.damping_ratio[k].shape == self.stable[k].shape,
                   f"stabilization order {self.orders[k]}: frequency, damping and stable differ in length")


@dataclass(frozen=True)
class ModalReview:
    """The identified modes against the model's.

    Attributes
    ----------
    frequency_hz, damping_ratio : ndarray, shape (n_id,)
    frequency_std_hz, damping_std : ndarray, shape (n_id,)
        Standard deviations (nan where unknown).
    mpc : ndarray, shape (n_id,)
        Modal phase collinearity, 0..1.
    model_mode : ndarray of int, shape (n_id,)
        Index of the paired model mode (-1: none).
    mac : ndarray, shape (n_id, n_model)
        MAC of identified (rows) against model (columns) shapes.
    model_frequency_hz : ndarray, shape (n_model,)
        ``|lambda| / 2 pi`` of the model's modes [Hz].
    model_damping_ratio : ndarray, shape (n_model,), optional
        The model's damping ratios (nan when not given).
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    frequency_std_hz: np.ndarray
    damping_std: np.ndarray
    mpc: np.ndarray
    model_mode: np.ndarray
    mac: np.ndarray
    model_frequency_hz: np.ndarray
    model_damping_ratio: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.model_damping_ratio is None:
            object.__setattr__(self, "model_damping_ratio", np.full(np.size(self.model_frequency_hz), np.nan))
        for name in ("frequency_hz", "damping_ratio", "frequency_std_hz", "damping_std", "mpc", "model_frequency_hz",
                     "model_damping_ratio"):
            object.__setattr__(self, name, _array(getattr(self, name)).reshape(-1))
        object.__setattr__(self, "model_mode", _array(self.model_mode, np.int64).reshape(-1))
        object.__setattr__(self, "mac", _array(self.mac))
        n = self.frequency_hz.size
        for name in ("damping_ratio", "frequency_std_hz", "damping_std", "mpc", "model_mode"):
            _check(getattr(self, name).size == n, f"modal {name}: {getattr(self, name).size} values for {n} modes")
        _check(self.mac.shape == (n, self.model_frequency_hz.size), f"MAC {self.mac.shape} != (identified, model)")
        _check(self.model_damping_ratio.size == self.model_frequency_hz.size, "modal model_damping_ratio: one per model mode")


@dataclass(frozen=True)
class Geometry:
    """The rig drawn at rest, in the reference frame [m].

    Attributes
    ----------
    body_names : tuple of str
    rest_transforms : ndarray, shape (n_bodies, 4, 4)
        Body frames at rest (``body_transforms(model, 0)``).
    box_centre_m, box_half_size_m : ndarray, shape (n_bodies, 3)
        Each body drawn as a box (reference frame, at rest).
    support_points_m : ndarray, shape (n_supports, 3)
        Where the supports hold body 0 (the hopper).
    support_names : tuple of str
    sensor_positions_m : ndarray, shape (n_sensors, 3)
        Sensor positions at rest; sensors ride on body 0.
    sensor_names : tuple of str
    sensor_axes : ndarray, shape (n_sensors, 3, 3), optional
        Row ``a`` is the unit direction of the sensor's axis ``a`` (x, y, z) in the reference
        frame; default the reference axes.
    sensor_bodies : tuple of str, optional
        The body each sensor rides on (default the first body).
    excitation_names : tuple of str
    excitation_points_m : ndarray, shape (n_excitations, 3)
        Where each excitation acts (the magnet's point, the hammer's) [m].
    excitation_directions : ndarray, shape (n_excitations, 3)
        Unit direction of each excitation (zero when it has none, e.g. a 3-axis hammer).
    joint_points_m : ndarray, shape (n_bodies, 3), optional
        Each body's joint origin on its parent [m] (drawn as the link from the parent).
    joint_axes : ndarray, shape (n_bodies, 3), optional
        A prismatic joint's axis (zero for a free body).
    """

    body_names: tuple[str, ...]
    rest_transforms: np.ndarray
    box_centre_m: np.ndarray
    box_half_size_m: np.ndarray
    support_points_m: np.ndarray
    support_names: tuple[str, ...]
    sensor_positions_m: np.ndarray
    sensor_names: tuple[str, ...]
    sensor_axes: np.ndarray | None = None
    sensor_bodies: tuple[str, ...] = ()
    excitation_names: tuple[str, ...] = ()
    excitation_points_m: np.ndarray | None = None
    excitation_directions: np.ndarray | None = None
    joint_points_m: np.ndarray | None = None
    joint_axes: np.ndarray | None = None

    def __post_init__(self) -> None:
        nb, ns, ne = len(self.body_names), len(self.sensor_names), len(self.excitation_names)
        defaults = {"sensor_axes": np.broadcast_to(np.eye(3), (ns, 3, 3)), "excitation_points_m": np.zeros((ne, 3)),
                    "excitation_directions": np.zeros((ne, 3)), "joint_points_m": self.box_centre_m,
                    "joint_axes": np.zeros((nb, 3))}
        for name, value in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        if not self.sensor_bodies:
            object.__setattr__(self, "sensor_bodies", (self.body_names[0],) * ns if nb else ())
        for name, shape in (("rest_transforms", (nb, 4, 4)), ("box_centre_m", (nb, 3)), ("box_half_size_m", (nb, 3)),
                            ("support_points_m", (len(self.support_names), 3)),
                            ("sensor_positions_m", (ns, 3)), ("sensor_axes", (ns, 3, 3)),
                            ("excitation_points_m", (ne, 3)), ("excitation_directions", (ne, 3)),
                            ("joint_points_m", (nb, 3)), ("joint_axes", (nb, 3))):
            object.__setattr__(self, name, _array(getattr(self, name)).reshape(shape))
        _check(len(self.sensor_bodies) == ns and set(self.sensor_bodies) <= set(self.body_names),
               f"geometry sensor_bodies {self.sensor_bodies} must name one body per sensor")

    def body_index(self, name: str) -> int:
        """Index of body ``name``."""
        return self.body_names.index(name)

    def box_corners(self) -> np.ndarray:
        """The 8 corners [m] of every body's box, ``(body, corner, xyz)``."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        return self.box_centre_m[:, None] + signs * self.box_half_size_m[:, None]


@dataclass(frozen=True)
class ShapeAnimation:
    """Mode shapes in the model's coordinates and the body frames over one cycle.

    Attributes
    ----------
    label : str
        ``"model"`` or ``"measured"``.
    coordinates : tuple of str
        Generalized coordinates (``x1 ... x2``).
    frequency_hz : ndarray, shape (n_modes,)
    shapes : ndarray, complex, shape (n_dof, n_modes)
    transforms : ndarray, shape (n_modes, n_frames, n_bodies, 4, 4)
        Body frames displaced by the exaggerated shape at phases ``2 pi k / n_frames``.
    scale : ndarray, shape (n_modes,)
        Exaggeration applied to each unit shape [m or rad per unit shape].
    damping_ratio : ndarray, shape (n_modes,), optional
        Damping ratio of each mode (nan when not given).
    peak_m : float
        The largest point displacement drawn for every mode [m] (the stated amplitude).
    """

    label: str
    coordinates: tuple[str, ...]
    frequency_hz: np.ndarray
    shapes: np.ndarray
    transforms: np.ndarray
    scale: np.ndarray
    damping_ratio: np.ndarray | None = None
    peak_m: float = 0.04

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_hz", _array(self.frequency_hz).reshape(-1))
        damping = np.full(self.frequency_hz.size, np.nan) if self.damping_ratio is None else self.damping_ratio
        object.__setattr__(self, "damping_ratio", _array(damping).reshape(-1))
        _check(self.damping_ratio.size == self.frequency_hz.size, f"{self.label} damping_ratio: one per mode")
        object.__setattr__(self, "shapes", _array(self.shapes, complex))
        object.__setattr__(self, "transforms", _array(self.transforms))
        object.__setattr__(self, "scale", _array(self.scale).reshape(-1))
        m = self.frequency_hz.size
        _check(self.shapes.shape == (len(self.coordinates), m), f"{self.label} shapes {self.shapes.shape} != (dof, modes)")
        _check(self.transforms.ndim == 5 and self.transforms.shape[0] == m and self.transforms.shape[3:] == (4, 4),
               f"{self.label} transforms {self.transforms.shape} != (modes, frames, bodies, 4, 4)")

    @property
    def frames(self) -> int:
        """Frames per cycle."""
        return int(self.transforms.shape[1])


@dataclass(frozen=True)
class UpdateHistory:
    """The model update, one row per iteration (row 0: the initial model).

    Attributes
    ----------
    parameter_names : tuple of str
    parameters : ndarray, shape (n_iterations, n_parameters)
        Parameter values [their SI units].
    cost : ndarray, shape (n_iterations,)
        The update's cost (sum of squared weighted residuals) at each iteration.
    parameter_units : tuple of str, optional
        SI unit of each parameter (``"N/m"``, ``"N s/m"``).
    parameter_std : ndarray, shape (n_parameters,), optional
        Standard deviation of each final value [its unit] (nan when unknown).
    model_frf : tuple of ndarray, complex, shape (n_iterations, n_out, n_in, n_f), or None
        The model FRF at each iteration, one array per ``ReviewInputs.frfs`` entry, on
        its ``frequency_hz``.
    frf_error_db : (float, float), optional
        The update's FRF error [dB] before and after (its one improvement measure, as the
        command line and the report state it); nan when not known.
    """

    parameter_names: tuple[str, ...]
    parameters: np.ndarray
    cost: np.ndarray
    model_frf: tuple[np.ndarray, ...] | None = None
    parameter_units: tuple[str, ...] = ()
    parameter_std: np.ndarray | None = None
    frf_error_db: tuple[float, float] = (float("nan"), float("nan"))

    def __post_init__(self) -> None:
        object.__setattr__(self, "cost", _array(self.cost).reshape(-1))
        n, p = self.cost.size, len(self.parameter_names)
        object.__setattr__(self, "parameter_units", tuple(self.parameter_units) or ("",) * p)
        std = np.full(p, np.nan) if self.parameter_std is None else self.parameter_std
        object.__setattr__(self, "parameter_std", _array(std).reshape(p))
        object.__setattr__(self, "frf_error_db", tuple(float(v) for v in self.frf_error_db))
        _check(len(self.parameter_units) == p, f"update: {len(self.parameter_units)} units for {p} parameters")
        object.__setattr__(self, "parameters", _array(self.parameters).reshape(n, len(self.parameter_names)))
        if self.model_frf is not None:
            object.__setattr__(self, "model_frf", tuple(_array(h, complex) for h in self.model_frf))
            for h in self.model_frf:
                _check(h.ndim == 4 and h.shape[0] == n, "update model_frf != (iterations, out, in, f)")

    @property
    def iterations(self) -> int:
        """Number of rows (initial model included)."""
        return int(self.cost.size)


@dataclass(frozen=True)
class SpectraReview:
    """An output-only test's response spectra, its modes and, apart, the machine's lines.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_f,)
    level_db : ndarray, shape (n_f,)
        The response channels' power spectral densities, each over its median, averaged
        [dB re the median level].
    channels : tuple of str
        The channels averaged.
    mode_hz : ndarray, shape (n_modes,)
        Frequencies of the identified modes [Hz].
    harmonic_hz : ndarray, shape (n_lines,)
        Frequencies of the lines (harmonics of the running machine, not modes) [Hz].
    harmonic_multiple : ndarray of int, shape (n_lines,)
        ``k`` when a line is ``k`` x a known operating frequency, 0 when not.
    harmonic_evidence : tuple of str
        Which tests called each line a line.
    """

    frequency_hz: np.ndarray
    level_db: np.ndarray
    channels: tuple[str, ...]
    mode_hz: np.ndarray
    harmonic_hz: np.ndarray
    harmonic_multiple: np.ndarray
    harmonic_evidence: tuple[str, ...]

    def __post_init__(self) -> None:
        for name in ("frequency_hz", "level_db", "mode_hz", "harmonic_hz"):
            object.__setattr__(self, name, _array(getattr(self, name)).reshape(-1))
        object.__setattr__(self, "harmonic_multiple", _array(self.harmonic_multiple, np.int64).reshape(-1))
        _check(self.level_db.size == self.frequency_hz.size,
               f"spectra level_db: {self.level_db.size} values for {self.frequency_hz.size} lines")
        n = self.harmonic_hz.size
        _check(self.harmonic_multiple.size == n and len(self.harmonic_evidence) == n,
               f"spectra: {n} harmonics need one multiple and one evidence each")


@dataclass(frozen=True)
class ReviewInputs:
    """Everything one review recording shows; absent parts are ``None`` or empty.

    Attributes
    ----------
    title : str
    streams : tuple of StreamTrace
    frfs : tuple of FrfReview
        One per test (e.g. the sweep's magnet FRFs and the hammer's); input names must
        differ between them.
    stabilization : StabilizationReview or None
    modal : ModalReview or None
    geometry : Geometry or None
    shapes : tuple of ShapeAnimation
        Model and measured (mapped to the model's coordinates) shapes, drawn side by side.
    update : UpdateHistory or None
    notes : str
        Markdown shown on the overview page (settings, warnings, provenance).
    spectra : SpectraReview or None
        An output-only test's response spectra with the harmonics apart from the modes.
    """

    title: str = "hopperid review"
    streams: tuple[StreamTrace, ...] = ()
    frfs: tuple[FrfReview, ...] = ()
    stabilization: StabilizationReview | None = None
    modal: ModalReview | None = None
    geometry: Geometry | None = None
    shapes: tuple[ShapeAnimation, ...] = ()
    update: UpdateHistory | None = None
    notes: str = ""
    spectra: SpectraReview | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frfs", tuple(self.frfs))
        names = [i for frf in self.frfs for i in frf.inputs]
        _check(len(names) == len(set(names)), f"FRF input names repeat across tests: {names}")
        if self.update is not None and self.update.model_frf is not None:
            _check(len(self.update.model_frf) == len(self.frfs) and all(
                h.shape[1:] == frf.measured.shape for h, frf in zip(self.update.model_frf, self.frfs)),
                "update model_frf needs one array per FrfReview, of its (out, in, f) shape")
        _check(not self.shapes or self.geometry is not None, "shape animations need a Geometry")
