"""Issue 12: the README's 8 free parameters on the sweep alone: the unexcited ones are
reported undetermined and held at their starting values (in the written model and the
margins), the rest updated; no exception whatever damping the fit reaches."""

from __future__ import annotations

import pytest

from hopperid.model import get_parameter


def test_unexcited_parameters_are_held_and_the_rest_updated(sweep_update, campaign):
    assert sweep_update.converged, sweep_update.message
    unexcited = {p for c in sweep_update.identifiability.undetermined if c.kind == "unexcited"
                 for p in c.parameters}
    assert unexcited, "the sweep drives the x-z plane only: some y parameter is unexcited"
    for name, estimate in sweep_update.parameters.items():
        written = get_parameter(sweep_update.model, name)
        if name in unexcited:
            assert not estimate.determined
            assert estimate.value == pytest.approx(estimate.initial, rel=1e-12)
            assert written == pytest.approx(estimate.initial, rel=1e-12)
        elif estimate.determined:
            assert written == estimate.value != estimate.initial
    assert len(sweep_update.margins) == 7 and all(m.statement for m in sweep_update.margins)
