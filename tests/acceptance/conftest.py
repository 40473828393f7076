"""Session fixtures: the virtual-rig campaign simulated once, each scenario identified once.

The logs (see :mod:`tests.acceptance.rig_logs`) are simulated into one session tmp folder
on first use; every identification and update below is shared by the tests that read it.
"""

from __future__ import annotations

import warnings

import pytest

from hopperid.experiment.identify import Identification
from hopperid.experiment.update import update_from_identification
from tests.acceptance.rig_logs import SHARED, Campaign, identify


@pytest.fixture(scope="session")
def campaign(tmp_path_factory) -> Campaign:
    return Campaign(tmp_path_factory.mktemp("rig"))


@pytest.fixture(scope="session")
def sweep_identification(campaign) -> Identification:
    return identify(campaign, ["sweep"])


@pytest.fixture(scope="session")
def quiet_sweep_identification(campaign) -> Identification:
    return identify(campaign, ["quiet_sweep"], setup="quiet")


@pytest.fixture(scope="session")
def both_identification(campaign) -> Identification:
    return identify(campaign, ["sweep", "hammer"])


@pytest.fixture(scope="session")
def soft_identification(campaign) -> Identification:
    return identify(campaign, ["soft_sweep", "soft_hammer"])


@pytest.fixture(scope="session")
def both_update(campaign, both_identification):
    """The 8 shared parameters updated from the nominal model on the sweep + hammer."""
    return update_from_identification(both_identification, campaign.model, list(SHARED))


@pytest.fixture(scope="session")
def sweep_update(campaign, sweep_identification):
    """The 8 shared parameters updated on the sweep alone."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return update_from_identification(sweep_identification, campaign.model, list(SHARED))
