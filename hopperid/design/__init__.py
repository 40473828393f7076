"""Design: which supports keep the hopper clear of resonance (``hopperid design``).

Data flow: a model (and optionally an update's uncertainty or a catalogue of mounts) ->
:func:`design` -> :class:`Design` (proposal, modes, binding constraint, sensitivities,
forced response) -> :func:`design_json` / :func:`plot_design` / :func:`verify_design`.
Criteria and method: docs/design.md.
"""

from hopperid.design.catalogue import Catalogue, CatalogueChoice, Part, read_catalogue
from hopperid.design.propose import Design, Operating, Robustness, check, design
from hopperid.design.problem import DEFAULT_VARY, Criteria, ModeSet, Space, design_space, \
    meets, mode_set, modes_at
from hopperid.design.robust import Probability, Uncertainty, probability, read_uncertainty, \
    uncertainty_from_results
from hopperid.design.solve import Constraint, SearchResult, search

__all__ = [
    "Catalogue", "CatalogueChoice", "Constraint", "Criteria", "DEFAULT_VARY", "Design",
    "ModeSet", "Operating", "Part", "Probability", "Robustness", "SearchResult", "Space", "Uncertainty",
    "check", "design", "design_space", "meets", "mode_set", "modes_at", "probability",
    "read_catalogue", "read_uncertainty", "search", "uncertainty_from_results",
]
