import numpy as np
import pytest

from cases import load_vehicle


@pytest.fixture(scope="session")
def set_a():
    return load_vehicle("paper_set_a")


@pytest.fixture(scope="session")
def set_b():
    return load_vehicle("paper_set_b")


@pytest.fixture
def rng():
    return np.random.default_rng(1)
