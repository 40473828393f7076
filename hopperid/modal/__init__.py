"""Modal parameter estimation from FRFs ``H[output, input, frequency]``.

Entry points: :func:`identify_plscf` (pLSCF + selection + output-error refinement + LSFD),
:func:`identify_era` (python-control ERA on impulse responses), :func:`identify_peaks`
(peak picking with half-power bandwidth or circle fit).
"""

from hopperid.modal.era import frf_to_irf, identify_era
from hopperid.modal.identify import identify_plscf
from hopperid.modal.indicators import ModePairing, mac, mpc, mpd, pair_modes
from hopperid.modal.lsfd import LsfdResult, lsfd
from hopperid.modal.modes import ModeFilters
from hopperid.modal.peak import circle_fit, half_power, identify_peaks
from hopperid.modal.plscf import plscf_diagram, plscf_poles
from hopperid.modal.refine import RefinedPoles, refine_poles
from hopperid.modal.results import (ModalResult, ModeEstimate, RejectedCandidate,
                                    StabilizationDiagram, StabilizationOrder)
from hopperid.modal.selection import PoleSelection, select_poles
from hopperid.modal.settings import Bootstrap, HankelSize, PoleChoice, StabilityTolerances
from hopperid.modal.shapes import shapes_to_coordinates

__all__ = [
    "Bootstrap", "HankelSize", "LsfdResult", "ModalResult", "ModeEstimate", "ModeFilters",
    "ModePairing", "PoleChoice", "PoleSelection", "RefinedPoles", "RejectedCandidate",
    "StabilityTolerances", "StabilizationDiagram", "StabilizationOrder", "circle_fit",
    "frf_to_irf", "half_power", "identify_era", "identify_peaks", "identify_plscf", "lsfd",
    "mac", "mpc", "mpd", "pair_modes", "plscf_diagram", "plscf_poles", "refine_poles",
    "select_poles", "shapes_to_coordinates",
]
