"""Shared pytest fixtures and the hypothesis profile of the test suite.

Hypothesis strategies for random spaces, signatures and interfaces live in `tests/strategies.py`
(`from tests.strategies import interfaces, signatures, ...`). Every test folder is a package
of `tests`, and helpers are imported by their full name (`from tests.synthesis.drift import ...`).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

from redax import Manager

# BDD work makes examples uneven in time: no per-example deadline; CI-sized example counts.
settings.register_profile(
    "ci", deadline=None, max_examples=50, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def mgr() -> Manager:
    """A fresh CUDD manager (no dynamic reordering)."""
    return Manager()
