"""Shared pytest fixtures and the hypothesis profile of the test suite.

Hypothesis strategies for random spaces, signatures and interfaces live in `tests/strategies.py`
(`from tests.strategies import interfaces, signatures, ...`). Every test folder is a package
of `tests`, and helpers are imported by their full name (`from tests.synthesis.drift import ...`).

The BDD engine of every `Manager()` in the suite (and in the scripts it runs) is one switch:
`--bdd-engine=cudd` on the command line, or `REDAX_BDD_ENGINE=cudd` in the environment
(oxidd by default, as in `Manager()`; `autoref` and `cudd` are the others). The core tests run
on that engine and on `autoref` as well (tests/core/conftest.py).
"""

from __future__ import annotations

import importlib.util
import os

import pytest
from hypothesis import HealthCheck, settings

from redax import Manager
from redax.core.bdd import ENGINE_VARIABLE, ENGINES, default_engine

# BDD work makes examples uneven in time: no per-example deadline; CI-sized example counts.
settings.register_profile(
    "ci", deadline=None, max_examples=50, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--bdd-engine", choices=ENGINES, default=None,
                     help=f"BDD engine of every Manager() (default: ${ENGINE_VARIABLE} or oxidd)")


def pytest_configure(config: pytest.Config) -> None:
    engine = config.getoption("--bdd-engine")
    if engine is not None:
        os.environ[ENGINE_VARIABLE] = engine
    if default_engine() == "oxidd" and importlib.util.find_spec("oxidd") is None:
        raise pytest.UsageError("the oxidd engine needs the extra: pip install -e '.[oxidd]'")


def pytest_report_header(config: pytest.Config) -> str:
    return f"BDD engine: {default_engine()}"


@pytest.fixture
def mgr() -> Manager:
    """A fresh manager on the suite's engine (no dynamic reordering)."""
    return Manager()
