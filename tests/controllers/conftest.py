"""Fixtures of the controller tests: a sound Dubins reach controller, synthesized once.

This folder is the package `tests.controllers`, so `controllers` and `envs` are the project's
packages (`pythonpath = ["."]` puts the project root on `sys.path`).
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

import envs
from controllers import ControllerPolicy
from redax import GameResult, Interface, MemorylessController, Problem
from redax.abstraction.samplers import Exhaustive
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize


@dataclass
class Synthesized:
    problem: Problem
    components: dict[str, Interface]
    result: GameResult

    @property
    def controller(self) -> MemorylessController | None:
        return self.result.controller


@pytest.fixture(scope="session")
def dubins() -> Synthesized:
    """The paper's Dubins reach problem, 7 bits per state, sound interval abstraction."""
    problem = dubins_problem(bits=7)
    comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                             executor="serial")
    result = synthesize(problem, comps)
    assert result.fixed_point and result.controller is not None
    return Synthesized(problem, comps, result)


@pytest.fixture(scope="session")
def dubins_policy(dubins: Synthesized) -> ControllerPolicy:
    """The Dubins policy for the environment with physical actions (v, omega)."""
    return ControllerPolicy(dubins.controller, action_map=dubins.problem.action_of)
