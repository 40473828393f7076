"""The defaults of every stage, in one place: the sections of a pipeline file
(``docs/pipeline-file.md``) as frozen dataclasses, whose class attributes are also the
command line's defaults (``hopperid identify``, ``update``, ``run``, ``design``).

Changing a default here changes it for the pipeline file, every command and the Python API
(``DEFAULT_BAND_HZ``, ``DEFAULT_ORDERS``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: The band [Hz] FRFs are estimated, identified and fitted over unless told otherwise.
DEFAULT_BAND_HZ: tuple[float, float] = (2.0, 45.0)
#: The model orders of the stabilization diagram of the Python API's one-FRF fit.
DEFAULT_ORDERS = range(2, 41)
#: The lowest model order of the stabilization diagram of test logs whose orders are sized
#: to the data (``[identify] orders`` absent, no ``--max-order``).
LOWEST_ORDER = 2
TIME_BASES = ("strict", "interpolate")
METHODS = ("plscf", "era", "peak")
DEFAULT_FREE = ("support.c_x", "support.c_y", "support.c_z", "support.b_x", "support.b_y",
                "support.b_z", "rod.c", "rod.b")


@dataclass(frozen=True)
class IngestSettings:
    """``[ingest]``: ``time_base`` is ``"interpolate"`` (default) or ``"strict"``."""

    time_base: str = "interpolate"


@dataclass(frozen=True)
class FrfSettings:
    """``[frf]``: ``band_hz`` [Hz], the band the FRFs are estimated over."""

    band_hz: tuple[float, float] = DEFAULT_BAND_HZ


@dataclass(frozen=True)
class IdentifySettings:
    """``[identify]``: ``method`` (plscf | era | peak) and model ``orders`` (lo, hi) of FRF
    tests (None: sized to each test's data, :func:`hopperid.experiment.checks.sized_orders`);
    ``output_only`` (None: automatic, when no log holds an excitation stream of the
    setup; True: always; False: never) and the known ``operating_hz`` [Hz] of output-only
    tests (None: the model file's excitation frequencies)."""

    method: str = "plscf"
    orders: tuple[int, int] | None = None
    output_only: bool | None = None
    operating_hz: tuple[float, ...] | None = None


@dataclass(frozen=True)
class UpdateSettings:
    """``[update]``: free parameter names, fit band [Hz], Tikhonov ``regularization`` (>= 0),
    user ``exclude`` list (``"s3.z:38-44"``) and ``gross_errors`` (detect and leave out)."""

    free: tuple[str, ...] = DEFAULT_FREE
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ
    regularization: float = 0.0
    exclude: tuple[str, ...] = ()
    gross_errors: bool = True


@dataclass(frozen=True)
class MarginSettings:
    """``[margins]``: the operating frequency [Hz] or band [Hz] and the required ratio.

    ``band_hz`` is ``(operating_hz, operating_hz)`` when a single frequency is given.
    """

    band_hz: tuple[float, float] = (7.957747, 7.957747)
    required_ratio: float = 0.15


@dataclass(frozen=True)
class DesignSettings:
    """``[design]``: design the supports on the updated model (docs/design.md).

    Attributes
    ----------
    band_hz : (float, float) or None
        Operating band [Hz]; None: the ``[margins]`` band.
    clearance : float or None
        Required separation ratio; None: ``[margins] required_ratio``.
    settle_s : float or None
        Settling time to 5 % [s]; None: no settling requirement.
    vary : tuple of str
        Varied parameters (default the six shared support parameters).
    bounds : tuple of (str, float, float)
        Bounds [SI] of some varied parameters.
    robust : bool
        Clear with >= 95 % probability under the update's parameter std.
    catalogue : Path or None
        Mount catalogue (TOML).
    across : tuple of (str, float, float)
        Operating ranges ``NAME = [lo, hi]`` [SI] the proposal must meet the criteria over
        (``hopperid design --across``), e.g. ``fill.m = [0.5, 10.0]``.
    margin : float or None
        The stated margin off each limit (``--margin``); None: the design's default.
    """

    band_hz: tuple[float, float] | None = None
    clearance: float | None = None
    settle_s: float | None = None
    vary: tuple[str, ...] = ("support.c_x", "support.c_y", "support.c_z", "support.b_x",
                             "support.b_y", "support.b_z")
    bounds: tuple[tuple[str, float, float], ...] = ()
    robust: bool = False
    catalogue: Path | None = None
    across: tuple[tuple[str, float, float], ...] = ()
    margin: float | None = None


@dataclass(frozen=True)
class ReviewSettings:
    """``[review]``: ``enabled`` writes review.rrd."""

    enabled: bool = True


@dataclass(frozen=True)
class ReportSettings:
    """``[report]``: ``log_frequency`` draws FRFs on a log-frequency axis;
    ``all_channels`` adds the small-multiples figure of every channel per test."""

    log_frequency: bool = False
    all_channels: bool = True


