"""Shared test set-up: floating-point errors raise, a seeded generator, the Agg backend,
``--runslow`` for the long sweeps, and the hypothesis profiles of the command-line properties."""

import os
from datetime import timedelta

import matplotlib
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# tests/test_cli_properties.py: derandomized (the same examples on every machine, no example
# database), each example a command run in-process under a 60 s deadline. "cli-quick" runs in
# the default suite; "cli-slow" in the test marked slow (--runslow), biased to cheap runs.
_CLI = dict(derandomize=True, database=None, deadline=timedelta(seconds=60),
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
            print_blob=True)
settings.register_profile("cli-quick", max_examples=25, **_CLI)
settings.register_profile("cli-slow", max_examples=2000, **_CLI)


def pytest_configure(config):
    # pytest-xdist runs one worker a core: each worker's numba loops then run on one thread
    # (parallel loops check for more than one), not a pool a core each, oversubscribing the
    # machine. The tests of thread-count independence set the count they need themselves.
    if os.environ.get("PYTEST_XDIST_WORKER"):
        import numba

        numba.set_num_threads(1)


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run tests marked slow (long convergence sweeps)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _raise_on_floating_point_errors():
    # a silent NaN, overflow or division by zero is a bug in a verification suite: make it an
    # exception. Underflow to zero is harmless, and scipy's integrators cause it on purpose
    # (np.nextafter towards zero when choosing a first step).
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
