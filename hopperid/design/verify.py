"""Close the loop: simulate the proposed rig, identify it and check the identified modes.

The virtual rig (:func:`hopperid.rig.simulate.simulate_test`, with its sensor noise,
quantization and anti-alias filter) runs a magnet sweep and a hammer test on the proposed
model; the tests are identified as a lab test would be
(:func:`hopperid.experiment.identify.identify_recordings`), and every identified mode is
checked against the design's criteria. A proposal sits on its binding limit by design, so a
mode within two identified standard deviations of a limit, or within the identification's
accuracy on the virtual rig (0.2 % in frequency, 3 % in decay rate, as the identification
and update acceptance tests hold it), counts as "clear within uncertainty".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.design.propose import Design
from hopperid.errors import DesignError

#: Identified values within this many standard deviations of a limit are not a failure...
STD_TOLERANCE = 2.0
#: ... nor within this relative accuracy of frequency and decay rate identification.
FREQUENCY_ACCURACY, DECAY_ACCURACY = 0.002, 0.03
#: Sweep and hammer records [s], output rate [Hz], identification band [Hz].
SWEEP_S, HAMMER_S, RATE_HZ, BAND_HZ = 60.0, 120.0, 200.0, (2.0, 45.0)


@dataclass(frozen=True)
class CheckedMode:
    """One identified mode against the criteria.

    Attributes
    ----------
    frequency_hz, damping_ratio, frequency_std_hz, damping_ratio_std : float
    model_mode : int or None
        1-based number of the proposal's paired mode.
    clear, settles : str
        "yes", "within uncertainty" or "NO".
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_ratio_std: float
    model_mode: int | None
    clear: str
    settles: str


@dataclass(frozen=True)
class Verification:
    """The verdict of :func:`verify_design`.

    Attributes
    ----------
    confirmed : bool
        Every identified mode is clear and settles (at least within uncertainty).
    modes : tuple of CheckedMode
    not_observed : tuple of int
        1-based proposal modes no test identified (not confirmed either way).
    statement : str
    """

    confirmed: bool
    modes: tuple[CheckedMode, ...]
    not_observed: tuple[int, ...]
    statement: str


def default_setup() -> Path:
    """The bundled rig setup (data/setup.toml beside the package)."""
    path = Path(__file__).resolve().parents[2] / "data" / "setup.toml"
    if not path.exists():
        raise DesignError("--verify: no --setup given and no bundled data/setup.toml")
    return path


def _grade(margin: float, std: float, accuracy: float) -> str:
    """``margin`` >= 0 is met; short of it by at most ``STD_TOLERANCE`` std or
    ``accuracy`` (absolute) is within uncertainty."""
    if margin >= 0:
        return "yes"
    tol = max(STD_TOLERANCE * std if np.isfinite(std) else 0.0, accuracy)
    return "within uncertainty" if -margin <= tol else "NO"


def check_mode(mode, d: Design) -> CheckedMode:
    """Grade one identified mode (an ``IdentifiedMode``) against the design's criteria."""
    c = d.criteria
    f, zeta = mode.frequency_hz, mode.damping_ratio
    f_std, z_std = mode.frequency_std_hz, mode.damping_ratio_std
    clear = _grade(max(c.below_hz - f, f - c.above_hz), f_std, FREQUENCY_ACCURACY * f)
    rate = zeta * 2 * np.pi * f
    rate_std = 2 * np.pi * np.hypot(f * z_std, zeta * f_std)
    settles = "yes" if c.settle_s is None else \
        _grade(rate - c.decay_rate, rate_std, DECAY_ACCURACY * c.decay_rate)
    number = None if mode.model_mode is None else int(mode.model_mode) + 1
    return CheckedMode(float(f), float(zeta), float(f_std), float(z_std), number, clear, settles)


def verify_design(d: Design, setup: str | Path | None = None, seed: int = 0) -> Verification:
    """Simulate a sweep and a hammer test of the proposed rig, identify and check them.

    Parameters
    ----------
    d : Design
    setup : str or Path, optional
        Rig setup (sensors, excitations); the bundled one by default.
    seed : int
        Seeds the two simulated tests (``seed``, ``seed + 1``).
    """
    from hopperid.ingest import load_setup
    from hopperid.experiment.identify import identify_recordings
    from hopperid.rig.simulate import RigOptions, simulate_test

    rig = load_setup(setup or default_setup())
    sweep, _ = simulate_test(d.model, rig, "chirp", duration_s=SWEEP_S, rate_hz=RATE_HZ,
                             band_hz=BAND_HZ, seed=seed)
    hammer, _ = simulate_test(d.model, rig, "hammer", duration_s=HAMMER_S, rate_hz=RATE_HZ,
                              seed=seed + 1, options=RigOptions(oversample=8))
    ident = identify_recordings([sweep, hammer], rig, d.model, band_hz=BAND_HZ)
    modes = tuple(check_mode(m, d) for m in ident.modes)
    seen = {m.model_mode for m in modes}
    missing = tuple(k for k in range(1, len(d.modes.frequency_hz) + 1) if k not in seen)
    confirmed = bool(modes) and all(m.clear != "NO" and m.settles != "NO" for m in modes)
    return Verification(confirmed, modes, missing, _statement(confirmed, modes, missing))


def _statement(confirmed: bool, modes: tuple[CheckedMode, ...], missing: tuple[int, ...]) -> str:
    bad = [m for m in modes if "NO" in (m.clear, m.settles)]
    head = (f"verify: {len(modes)} modes identified on the simulated proposed rig; "
            + ("all are clear of the band and settle" if confirmed else
               f"{len(bad)} fail: " + ", ".join(f"{m.frequency_hz:.2f} Hz" for m in bad)))
    close = [m for m in modes if "within uncertainty" in (m.clear, m.settles)]
    if close:
        head += (f" ({len(close)} within the identification's uncertainty of a limit: "
                 + ", ".join(f"{m.frequency_hz:.2f} Hz" for m in close) + ")")
    if missing:
        head += f"; proposal modes not observed: {', '.join(map(str, missing))}"
    return head


def verify_json(v: Verification) -> dict[str, Any]:
    """The ``verify`` entry of ``hopperid design --json``."""
    return {"confirmed": v.confirmed, "statement": v.statement,
            "not_observed": list(v.not_observed),
            "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                       "frequency_std_hz": _finite(m.frequency_std_hz),
                       "damping_ratio_std": _finite(m.damping_ratio_std),
                       "model_mode": m.model_mode, "clear": m.clear, "settles": m.settles}
                      for m in v.modes]}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
