import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

import pytest

from diffwear_ti import preset


@pytest.fixture(scope="session")
def paper():
    """The paper's Table 1 parameter set."""
    return preset("sichani_bezin_2019")


@pytest.fixture(scope="session")
def taichi_cpu():
    """Taichi on the CPU, initialised once for the whole test session (two threads)."""
    from diffwear_ti.backend import init_taichi

    return init_taichi("cpu", threads=2)
