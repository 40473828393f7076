"""The chi-square upper quantile of even degrees of freedom (the gross-error search's
critical level) against scipy.special.chdtri and the closed form of two degrees."""

from __future__ import annotations

import numpy as np
import pytest

from hopperid.updating.chi2 import chi2_isf_even


@pytest.mark.parametrize("p", [1e-8, 1e-3, 0.05, 0.5, 0.9])
def test_equals_scipy_chdtri(p):
    scipy_special = pytest.importorskip("scipy.special")
    dof = np.array([2, 4, 6, 10, 20, 50, 120, 300, 1000, 2400])
    np.testing.assert_allclose(chi2_isf_even(dof, p), scipy_special.chdtri(dof, p), rtol=1e-10)


def test_two_degrees_of_freedom_is_an_exponential():
    """chi2_2 is exponential with mean 2: P(X > x) = exp(-x / 2), so x = -2 log p."""
    for p in (1e-3, 0.2, 0.7):
        assert chi2_isf_even(np.array([2]), p)[0] == pytest.approx(-2 * np.log(p), rel=1e-13)


def test_keeps_the_shape_and_refuses_odd_or_small_degrees():
    dof = np.array([[2, 4], [4, 2]])
    x = chi2_isf_even(dof, 1e-3)
    assert x.shape == (2, 2) and x[0, 0] == x[1, 1] and x[0, 1] == x[1, 0]
    for bad in ([3], [0]):
        with pytest.raises(ValueError, match="even and >= 2"):
            chi2_isf_even(np.array(bad), 1e-3)
    with pytest.raises(ValueError, match="must lie in"):
        chi2_isf_even(np.array([2]), 1.0)
