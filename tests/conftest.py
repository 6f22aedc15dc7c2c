import os

import tempfile

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
# the elastic-limit table is computed by this session (and shared with its worker processes), never read
# from a cache an earlier version left behind
os.environ["DIFFWEAR_CACHE_DIR"] = tempfile.mkdtemp(prefix="diffwear_test_cache_")
# the commands the tests start draw their figures in their own process (a run's workers cost each test start-up
# CPU for a few small figures); tests/test_figure_workers.py runs them
os.environ["DIFFWEAR_FIGURE_WORKERS"] = "0"

import pytest

from diffwear_ti import preset


@pytest.fixture(scope="session")
def paper():
    """The paper's Table 1 parameter set."""
    return preset("sichani_bezin_2019")


@pytest.fixture(scope="session")
def taichi_cpu():
    """Taichi on the CPU, initialised once for the whole test session (two threads)."""
    from diffwear_ti.engine.backend import init_taichi

    return init_taichi("cpu", threads=2)
