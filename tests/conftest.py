import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from antenna_drake.scenario import load_scenario


@pytest.fixture(scope="session")
def scenario_k1():
    return load_scenario("paper_k1")


@pytest.fixture(scope="session")
def geometry(scenario_k1):
    return scenario_k1.geometry()


@pytest.fixture
def rng():
    return np.random.default_rng(20221019)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")
