"""The core tests run twice: on the suite's engine and on the pure-Python `dd.autoref`."""

from __future__ import annotations

import pytest

from redax.core.bdd import ENGINE_VARIABLE, default_engine


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "core_engine" in metafunc.fixturenames:  # read when collecting, after --bdd-engine
        engines = sorted({default_engine(), "autoref"}, key=lambda e: e == "autoref")
        metafunc.parametrize("core_engine", engines, indirect=True)


@pytest.fixture(autouse=True)
def core_engine(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Every `Manager()` of the test is made on this engine."""
    monkeypatch.setenv(ENGINE_VARIABLE, request.param)
    return request.param
