import os

# Small dense linear algebra (matrices of a few hundred rows) is fastest on one BLAS thread, and OpenBLAS's
# spinning threads slow it 10-20 times on a loaded 2-core machine (benchmarks/README.md). Set before numpy loads.
for _k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_k, "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from antenna_drake.config.scenario import load_scenario  # noqa: E402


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


# tests/data holds inputs, not tests: the example plug-in package there is installed by a test, never imported here.
collect_ignore = ["data"]
