import os
import shutil
import tempfile

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
# a table the engine caches (the elastic limits of a Poisson's ratio the package does not ship) is computed by this
# test run (and shared with its worker processes: pytest-xdist's and the commands' it starts), never read from a
# cache an earlier version left behind. The run's first process (the only one, or xdist's controller) makes the
# folder; xdist's workers inherit it, and the first to need a table computes it while the others wait
# (plasticity's cache takes turns). The paper's rail's tables (nu = 0.3) are the package's own
# (plasticity.PACKAGED_TABLES, pinned by tests/test_plasticity.py).
SESSION_CACHE_ENV = "DIFFWEAR_TEST_CACHE_DIR"
if not (os.environ.get("PYTEST_XDIST_WORKER") and os.environ.get(SESSION_CACHE_ENV)):
    os.environ[SESSION_CACHE_ENV] = tempfile.mkdtemp(prefix="diffwear_test_cache_")
    MADE_CACHE = True
else:
    MADE_CACHE = False
os.environ["DIFFWEAR_CACHE_DIR"] = os.environ[SESSION_CACHE_ENV]
# the commands the tests start draw their figures in their own process (a run's workers cost each test start-up
# CPU for a few small figures); tests/test_figure_workers.py runs them
os.environ["DIFFWEAR_FIGURE_WORKERS"] = "0"

import pytest

from diffwear_ti import preset

SLOWEST_FIRST = (
    "test_studies.py",
    "test_distributed.py",
    "test_contact_models.py",
    "test_calibrate.py",
    "test_dynamics.py",
    "test_inputs.py",
    "test_contact_patch.py",
    "test_bogie_engine.py",
    "test_study_commands.py",
    "test_checkpoint.py",
    "test_fuzz_commands.py",
    "test_wear_engine.py",
    "test_resolved_pressure.py",
    "test_readback.py",
    "test_cli_safety.py",
    "test_envelope.py",
    "test_figure_workers.py",
    "test_stages.py",
)
"""The modules that take longest, slowest first (their tests' ``--durations`` summed), started first so that the
two processes end together: with ``--dist loadfile`` a module runs whole in one process, and a slow one started
last keeps the other waiting. Every module of 25 s or more in a run of the whole suite, in its order there;
test_bogie_config.py (under 1 s) and test_passage.py (7 s) are among the short ones that fill the ends."""


def pytest_configure(config):
    """Under xdist the modules go out in SLOWEST_FIRST's order, not by their count."""
    if MADE_CACHE and getattr(config.option, "numprocesses", None):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(SLOWEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def pytest_unconfigure(config):
    if MADE_CACHE:
        shutil.rmtree(os.environ[SESSION_CACHE_ENV], ignore_errors=True)


@pytest.fixture(scope="session")
def paper():
    """The paper's Table 1 parameter set."""
    return preset("sichani_bezin_2019")


@pytest.fixture(scope="session")
def taichi_cpu():
    """Taichi on the CPU, initialised once per test process (two threads; each xdist worker is a process of its
    own)."""
    from diffwear_ti.engine.backend import init_taichi

    return init_taichi("cpu", threads=2)


@pytest.fixture(scope="session")
def engine(taichi_cpu, paper):
    """The paper's DynamicsEngine, built once per test process and shared by the modules that run it as it is;
    tests that change its config build their own."""
    from diffwear_ti.engine.host import DynamicsEngine

    return DynamicsEngine(paper)


@pytest.fixture(scope="session")
def run_cli(taichi_cpu):
    """``main(args)`` in this process on two Taichi threads (the session's): the command's exit status."""
    from diffwear_ti.cli import main

    def run(*args):
        return main([*map(str, args), "--threads", "2"])

    return run


@pytest.fixture(scope="session")
def short_study():
    """``short_study(mgt=1.0, **study_keys)``: the built-in default study's data (the command line's, the paper's
    Figure 14 weld repair under mixed traffic), a fresh dict at each call, whose ``[study]`` table is only
    ``total_mgt = mgt`` and the keys given."""
    from diffwear_ti.commands.configs import default_study_data

    def make(mgt=1.0, **study_keys):
        data = default_study_data()
        data["study"] = dict(total_mgt=mgt, **study_keys)
        return data

    return make
