"""Test-suite settings shared by every test directory.

Hypothesis runs derandomised by default, so CI on a clean clone sees the same examples
every time (a property test that fails, fails reproducibly, not on one run in fifty).
Search for new counterexamples with the exploring profile::

    python -m pytest --hypothesis-profile=explore tests/metrics

The suite runs on several pytest-xdist workers (``-n auto`` in ``addopts``); benchmarks
time the machine and are refused there: run them serially (``motionopt bench``, or
``-m bench -n 0``).
"""

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("ci")


def pytest_configure(config: pytest.Config) -> None:
    markexpr = config.getoption("markexpr", "") or ""
    parallel = (config.getoption("numprocesses", None) or 0) not in (0, "0")
    if parallel and "bench" in markexpr and "not bench" not in markexpr:
        raise pytest.UsageError("benchmarks run serially (their ratios time this machine): "
                                "add -n 0, or run `motionopt bench`")
