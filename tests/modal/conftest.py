"""Shared synthetic FRFs (session-scoped: built once)."""

import pytest

from modal_synthetic import make_frf


@pytest.fixture(scope="session")
def two_refs():
    """Accelerance, electromagnet-like reference 0 and hammer-like reference 1."""
    return make_frf(inputs=(0, 1))


@pytest.fixture(scope="session")
def electromagnet():
    """Only the electromagnet-like reference: 4 x-z modes, two of them weak."""
    return make_frf(inputs=(0,))
