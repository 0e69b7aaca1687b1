"""What a configuration checks against its rule's factory follows the factory registered now, not one read before."""

from __future__ import annotations

import inspect

import pytest

import etzd
from etzd import RunConfig
from etzd.errors import EtzdError

NAME = "signature-probe"


def _with_gamma(lam, gamma, epsilon=1e-6):
    return etzd.ETZD(lam, gamma)


def _without_gamma(lam, epsilon=1e-6):
    return etzd.ZD(lam)


@pytest.fixture
def probe():
    yield
    if NAME in etzd.CONTROLLERS:
        etzd.CONTROLLERS.remove(NAME)


def test_a_replaced_factory_is_checked_by_its_own_signature(probe):
    etzd.CONTROLLERS.add(NAME, _with_gamma)
    assert RunConfig("rhomboid", NAME, 50.0, 15.0, options={"epsilon": 2e-6}).gamma == 15.0
    with pytest.raises(EtzdError, match="gamma is required"):
        RunConfig("rhomboid", NAME, 50.0)
    etzd.CONTROLLERS.add(NAME, _without_gamma, replace=True)
    with pytest.raises(EtzdError, match="takes no gamma"):
        RunConfig("rhomboid", NAME, 50.0, 15.0)
    assert RunConfig("rhomboid", NAME, 50.0, options={"epsilon": 2e-6}).options == (("epsilon", 2e-6),)
    with pytest.raises(EtzdError, match="takes no sigma"):
        RunConfig("rhomboid", NAME, 50.0, options={"sigma": 1.0})
    assert etzd.config.factory_parameters(_without_gamma) == {"epsilon": 1e-6}
    assert etzd.config.factory_parameters(_with_gamma) == {"gamma": inspect.Parameter.empty, "epsilon": 1e-6}
