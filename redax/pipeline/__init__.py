"""The pipeline: a declared `Problem`, the stages from abstraction to controller, the black-box
`System` API on top of them, and cascades (an inner loop inside an outer game)."""

from redax.pipeline.cascade import InnerLoop, inner_loop
from redax.pipeline.cascade_file import load_cascade, save_cascade
from redax.pipeline.problem import Problem
from redax.pipeline.stages import (
    NodeBudget,
    abstract_problem,
    node_schedule,
    predecessor,
    synthesize,
)
from redax.pipeline.system import (
    ODE,
    BlackBox,
    Component,
    Control,
    Enclosure,
    Reach,
    ReachAndStay,
    Safety,
    Solution,
    State,
    build_problem,
    synthesize_controller,
)

__all__ = [
    "abstract_problem", "BlackBox", "build_problem", "Component", "Control", "Enclosure",
    "inner_loop", "InnerLoop", "load_cascade", "node_schedule", "NodeBudget", "ODE", "predecessor",
    "Problem", "Reach", "ReachAndStay", "Safety", "save_cascade", "Solution", "State",
    "synthesize", "synthesize_controller",
]
