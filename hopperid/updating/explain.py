"""Why a combination of parameters is not determined, and which test would determine it.

The modes a combination governs are those whose eigenvalues it changes most: for unit
direction ``v`` in ``theta = ln p`` and mass-normalised undamped shapes ``phi_r``,
``d(omega_r^2) / omega_r^2 = phi_r^T (dC_v - omega_r^2 dM_v) phi_r / omega_r^2`` and the
relative change of the modal damping ``phi_r^T dB_v phi_r / phi_r^T B phi_r``. A mode is
excited by a reference if its modal force ``|phi_r^T Q|`` is not negligible next to the
other modes', and seen if its sensor response ``|S(omega_r) phi_r|`` is not.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.model.kinematics import Coordinate, model_coordinates
from hopperid.model.lagrange import LinearModel
from hopperid.model.modes import dominant_coordinates, generalized_eigh, modal_analysis, \
    undamped_frequency_hz
from hopperid.updating.problem import UpdateProblem

_NEGLIGIBLE = 1e-6
#: The share of a governed mode's energy that makes a coordinate one it moves [-].
_DOMINANT_SHARE = 0.1


def governed_modes(problem: UpdateProblem, lm: LinearModel, theta: np.ndarray,
                   v: np.ndarray, share: float = 0.2,
                   undamped: tuple[np.ndarray, np.ndarray] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modes (indices), undamped frequencies [Hz] and shapes of the modes ``v`` governs.

    ``undamped``: ``lm``'s :func:`~hopperid.model.modes.generalized_eigh`, when computed
    already.
    """
    omega2, phi = generalized_eigh(lm.C, lm.M) if undamped is None else undamped
    w = v * np.exp(theta)
    dm, db, dc = (np.tensordot(w, d, 1) for d in (problem.dM, problem.dB, problem.dC))
    modal = lambda a: np.einsum("ir,ij,jr->r", phi, a, phi)   # noqa: E731
    stiff = np.abs(modal(dc) - omega2 * modal(dm)) / np.maximum(omega2, 1e-12)
    damp = np.abs(modal(db)) / np.maximum(np.abs(modal(lm.B)), 1e-300)
    sens = stiff + damp
    keep = np.flatnonzero(sens >= share * sens.max()) if sens.max() > 0 else np.array([], int)
    return keep, undamped_frequency_hz(omega2[keep]), phi[:, keep]


def suggested_test(coordinates: Sequence[Coordinate]) -> str:
    """A test that excites motion in ``coordinates`` (e.g. "a hammer impact with a y
    component"): a force along the free bodies' translations, a moment about their
    rotations, an excitation along a slide for a prismatic joint's coordinate."""
    free = [c for c in coordinates if c.joint == "free"]
    forces = sorted({c.axis for c in free if not c.rotation})
    moments = sorted({c.axis for c in free if c.rotation})
    slides = [c for c in coordinates if c.joint != "free"]
    parts = []
    if forces:
        parts.append(f"a hammer impact with a {' and '.join(forces)} component")
    if moments:
        about = " and ".join(moments)
        parts.append(("an impact" if not forces else "struck") +
                     f" off the mass centre so that it gives a moment about {about}")
    for body in dict.fromkeys(c.body for c in slides):
        names = ", ".join(c.name for c in slides if c.body == body)
        parts.append(f"an excitation of the {body} along its slide ({names}: the "
                     f"magnet, or an impact on the {body})")
    return ", ".join(parts) if parts else "a reference that excites the modes it governs"


def _excited(problem: UpdateProblem, phi: np.ndarray, f_hz: np.ndarray,
             omega2_all: np.ndarray, phi_all: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per governed mode: excited by some reference / seen in the band by some test."""
    excited = np.zeros(phi.shape[1], bool)
    seen = np.zeros(phi.shape[1], bool)
    for arrays in problem.tests:
        force_all = np.abs(phi_all.T @ arrays.Q).max(axis=0)          # per input
        force = np.abs(phi.T @ arrays.Q)                               # (mode, in)
        excited |= np.any(force > _NEGLIGIBLE * np.maximum(force_all, 1e-300), axis=1)
        in_band = (f_hz >= arrays.frequency_hz[0]) & (f_hz <= arrays.frequency_hz[-1])
        seen |= in_band
    return excited, seen


def explain(problem: UpdateProblem, lm: LinearModel, theta: np.ndarray, v: np.ndarray,
            kind: str, elements: list[str]) -> tuple[str, str]:
    """The reason a combination ``v`` is undetermined and the test that would determine it."""
    if kind == "model":
        who = ", ".join(elements) if elements else "these parameters"
        return (f"{who} act identically on the rigid bodies in every FRF (M, B and C do not "
                "change along this combination), so no FRF test can determine it",
                f"a test of the elements themselves, e.g. a static stiffness test of "
                f"{who} one by one, or a force measurement under each")
    omega2_all, phi_all = generalized_eigh(lm.C, lm.M)
    modes, f_hz, phi = governed_modes(problem, lm, theta, v, undamped=(omega2_all, phi_all))
    excited, seen = _excited(problem, phi, f_hz, omega2_all, phi_all)
    dominant = [dominant_coordinates(phi[:, k], _DOMINANT_SHARE) for k in range(phi.shape[1])]
    shown_hz = modal_analysis(lm).frequency_hz[modes]    # |lambda| / 2 pi, as every output
    listing = ", ".join(f"{m + 1} ({f:.2f} Hz: {', '.join(lm.coordinates[i] for i in dom)})"
                        for m, f, dom in zip(modes, shown_hz, dominant))
    refs = ", ".join(a.name for a in problem.tests)
    structure = model_coordinates(problem.model)
    test = suggested_test([structure[i] for i in dict.fromkeys(i for d in dominant for i in d)])
    if not np.any(excited):
        reason = f"no reference of the tests ({refs}) excites the mode(s) it governs: {listing}"
    elif not np.any(seen):
        reason = f"the mode(s) it governs lie outside the fitted band: {listing}"
        test = f"a band that holds mode(s) {', '.join(str(m + 1) for m in modes)}"
    else:
        reason = (f"the mode(s) it governs respond too weakly in the data ({refs}) to fix "
                  f"it: {listing}")
        test = f"{test}, or more averages"
    return reason, test
