"""Close the loop: simulate the proposed rig, identify it and check the identified modes.

The virtual rig (:func:`hopperid.rig.simulate.simulate_test`, with its sensor noise,
quantization and anti-alias filter) runs a magnet sweep and a hammer test on the proposed
model; the tests are identified as a lab test would be
(:func:`hopperid.experiment.identify.identify_recordings`), and every identified mode is
checked against the design's criterion. A mode within two identified standard deviations of a
limit, or within the identification's accuracy on the virtual rig (0.2 % in frequency, 3 % in
decay rate, as the identification and update acceptance tests hold it), counts as "clear
within uncertainty". A proposal mode within 10 % of a limit that no test identified is NOT
VERIFIED: the verification says so and is not confirmed (the modes at issue are the ones it
must see).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hopperid.design.propose import Design
from hopperid.model.criterion import clearance_slack, settle_slack
from hopperid.settings import DEFAULT_BAND_HZ

#: Identified values within this many standard deviations of a limit are not a failure...
STD_TOLERANCE = 2.0
#: ... nor within this relative accuracy of frequency and decay rate identification.
FREQUENCY_ACCURACY, DECAY_ACCURACY = 0.002, 0.03
#: A proposal mode whose slack to a limit is below this [log units] is "at issue": it must
#: be identified for the proposal to be verified.
ISSUE_SLACK = float(np.log(1.10))
#: An unpaired identified mode this close (relative) to an unobserved proposal mode is it.
FREQUENCY_PAIRING = 0.01
#: Sweep and hammer records [s], output rate [Hz], identification band [Hz].
SWEEP_S, HAMMER_S, RATE_HZ, BAND_HZ = 60.0, 120.0, 200.0, DEFAULT_BAND_HZ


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
    paired_by : {"shape", "frequency"}
        How ``model_mode`` was found: the identification's pairing, or (for a mode it left
        unpaired) the only unobserved proposal mode within :data:`FREQUENCY_PAIRING` of it.
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_ratio_std: float
    model_mode: int | None
    clear: str
    settles: str
    paired_by: str = "shape"


@dataclass(frozen=True)
class Verification:
    """The verdict of :func:`verify_design`.

    Attributes
    ----------
    confirmed : bool
        Every identified mode is clear and settles (at least within uncertainty) and every
        mode at issue was identified.
    modes : tuple of CheckedMode
    not_observed : tuple of int
        1-based proposal modes no test identified.
    at_issue : tuple of int
        1-based proposal modes within 10 % of a limit (:data:`ISSUE_SLACK`).
    not_verified : tuple of int
        The modes at issue that no test identified: neither clear nor failed, NOT VERIFIED.
    statement : str
    """

    confirmed: bool
    modes: tuple[CheckedMode, ...]
    not_observed: tuple[int, ...]
    at_issue: tuple[int, ...]
    not_verified: tuple[int, ...]
    statement: str


def _grade(margin: float, std: float, accuracy: float) -> str:
    """``margin`` >= 0 is met; short of it by at most ``STD_TOLERANCE`` std or
    ``accuracy`` (absolute) is within uncertainty."""
    if margin >= 0:
        return "yes"
    tol = max(STD_TOLERANCE * std if np.isfinite(std) else 0.0, accuracy)
    return "within uncertainty" if -margin <= tol else "NO"


def check_mode(mode, d: Design) -> CheckedMode:
    """Grade one identified mode (an ``IdentifiedMode``) against the design's criteria."""
    c = d.criteria.criterion
    f, zeta = mode.frequency_hz, mode.damping_ratio
    f_std, z_std = mode.frequency_std_hz, mode.damping_ratio_std
    clear = _grade(max(c.below_hz - f, f - c.above_hz), f_std, FREQUENCY_ACCURACY * f)
    rate = zeta * 2 * np.pi * f
    rate_std = 2 * np.pi * np.hypot(f * z_std, zeta * f_std)
    settles = "yes" if c.settle_s is None else \
        _grade(rate - c.decay_rate_1_s, rate_std, DECAY_ACCURACY * c.decay_rate_1_s)
    number = None if mode.model_mode is None else int(mode.model_mode) + 1
    return CheckedMode(float(f), float(zeta), float(f_std), float(z_std), number, clear, settles)


def verify_design(d: Design, setup: str | Path, seed: int = 0) -> Verification:
    """Simulate a sweep and a hammer test of the proposed rig, identify and check them.

    Parameters
    ----------
    d : Design
    setup : str or Path
        Rig setup file: the sensors and excitations the virtual rig simulates.
    seed : int
        Seeds the two simulated tests (``seed``, ``seed + 1``).
    """
    from hopperid.ingest import load_setup
    from hopperid.experiment.identify import identify_recordings
    from hopperid.rig.simulate import RigOptions, simulate_test

    rig = load_setup(setup)
    sweep, _ = simulate_test(d.model, rig, "chirp", duration_s=SWEEP_S, rate_hz=RATE_HZ,
                             band_hz=BAND_HZ, seed=seed)
    hammer, _ = simulate_test(d.model, rig, "hammer", duration_s=HAMMER_S, rate_hz=RATE_HZ,
                              seed=seed + 1, options=RigOptions(oversample=8))
    ident = identify_recordings([sweep, hammer], rig, d.model, band_hz=BAND_HZ)
    return verdict(d, tuple(check_mode(m, d) for m in ident.modes))


def at_issue(d: Design) -> tuple[int, ...]:
    """1-based proposal modes (numbered as the identification pairs them,
    :func:`hopperid.model.modal_analysis`) whose clearance or settling slack is below
    :data:`ISSUE_SLACK` (the modes a verification must see)."""
    from hopperid.model import assemble, modal_analysis

    c = d.criteria.criterion
    modes = modal_analysis(assemble(d.model))
    f, z = modes.frequency_hz, modes.damping_ratio
    slack = np.minimum(clearance_slack(f, z, c), settle_slack(f, z, c))
    return tuple(int(k) + 1 for k in np.flatnonzero(slack < ISSUE_SLACK))


def _pair_by_frequency(d: Design, modes: tuple[CheckedMode, ...]) -> tuple[CheckedMode, ...]:
    """Unpaired identified modes given the unobserved proposal mode within
    :data:`FREQUENCY_PAIRING` of their frequency, when exactly one is."""
    import dataclasses

    from hopperid.model import assemble, modal_analysis

    f = modal_analysis(assemble(d.model)).frequency_hz
    seen = {m.model_mode for m in modes}
    out = []
    for m in modes:
        near = [k + 1 for k in range(len(f)) if k + 1 not in seen
                and abs(f[k] - m.frequency_hz) <= FREQUENCY_PAIRING * f[k]]
        if m.model_mode is None and len(near) == 1:
            m = dataclasses.replace(m, model_mode=near[0], paired_by="frequency")
            seen.add(near[0])
        out.append(m)
    return tuple(out)


def verdict(d: Design, modes: tuple[CheckedMode, ...]) -> Verification:
    """The verification of ``d`` from its checked identified modes: a mode at issue that
    no test identified is NOT VERIFIED (never clear)."""
    modes = _pair_by_frequency(d, modes)
    seen = {m.model_mode for m in modes}
    missing = tuple(k for k in range(1, len(d.modes.frequency_hz) + 1) if k not in seen)
    issue = at_issue(d)
    unverified = tuple(k for k in issue if k in missing)
    confirmed = bool(modes) and not unverified and \
        all(m.clear != "NO" and m.settles != "NO" for m in modes)
    return Verification(confirmed, modes, missing, issue, unverified,
                        _statement(modes, missing, unverified))


def _statement(modes: tuple[CheckedMode, ...], missing: tuple[int, ...],
               unverified: tuple[int, ...]) -> str:
    bad = [m for m in modes if "NO" in (m.clear, m.settles)]
    head = f"verify: {len(modes)} modes identified on the simulated proposed rig; "
    if bad:
        head += f"{len(bad)} fail: " + ", ".join(f"{m.frequency_hz:.2f} Hz" for m in bad)
    elif unverified:
        head += "the identified ones are clear and settle"
    else:
        head += "all are clear of the band and settle"
    by_f = [m for m in modes if m.paired_by == "frequency"]
    if by_f:
        head += (" (paired by frequency alone, the identification left them unpaired: "
                 + ", ".join(f"mode {m.model_mode} at {m.frequency_hz:.2f} Hz" for m in by_f) + ")")
    close = [m for m in modes if "within uncertainty" in (m.clear, m.settles)]
    if close:
        head += (f" ({len(close)} within the identification's uncertainty of a limit: "
                 + ", ".join(f"{m.frequency_hz:.2f} Hz" for m in close) + ")")
    if unverified:
        head += (f"; NOT VERIFIED: proposal modes {', '.join(map(str, unverified))} are within "
                 f"{100 * np.expm1(ISSUE_SLACK):.0f} % of a limit and no test identified them")
    rest = [k for k in missing if k not in unverified]
    if rest:
        head += f"; proposal modes not observed (away from the limits): {', '.join(map(str, rest))}"
    return head


def verify_json(v: Verification) -> dict[str, Any]:
    """The ``verify`` entry of ``hopperid design --json``."""
    return {"confirmed": v.confirmed, "statement": v.statement,
            "not_observed": list(v.not_observed), "at_issue": list(v.at_issue),
            "not_verified": list(v.not_verified),
            "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                       "frequency_std_hz": _finite(m.frequency_std_hz),
                       "damping_ratio_std": _finite(m.damping_ratio_std),
                       "model_mode": m.model_mode, "paired_by": m.paired_by,
                       "clear": m.clear, "settles": m.settles}
                      for m in v.modes]}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
