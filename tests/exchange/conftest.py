"""Shared universal files of the known 8-DOF system (session scope: written once)."""

from pathlib import Path

import pytest

from tests.exchange.uff_system import make_system, write_with_pyuff


@pytest.fixture(scope="session")
def system():
    """12 responses, 1 reference, 1 % relative noise + a floor at 1/300 of the peak."""
    return make_system()


@pytest.fixture(scope="session")
def uff_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("uff")


@pytest.fixture(scope="session")
def ascii_file(system, uff_dir) -> Path:
    """pyuff-written ASCII 58, accelerance in g/N."""
    return write_with_pyuff(uff_dir / "ascii.uff", system, binary=False, unit="g/N")


@pytest.fixture(scope="session")
def binary_file(system, uff_dir) -> Path:
    """pyuff-written binary 58b, accelerance in (m/s^2)/N."""
    return write_with_pyuff(uff_dir / "binary.uff", system, binary=True, unit="(m/s^2)/N")
