"""From BDD controllers to Gymnasium: continuous policies, shields, closed-loop validation.

- `ControllerPolicy`: observation -> action, single or batched, with SB3's `predict`.
- `ControllerShield`: a `gymnasium.Wrapper` that replaces disallowed actions by allowed ones.
- `HoldAction`: one controller step = `period` environment steps (zero-order hold).
- `validate`, `sample_winning`, `ValidationReport`, `Failure`: closed-loop runs from the winning
  set and their report; `validate_from_reset`: runs from the environment's own `reset()`;
  `survived`: the success of a task won by lasting to its time limit (CartPole).
- `plot_validation`: trajectories over the winning set; `plot_landings`: lander flights over the
  ground and the pad.
- `GymSimulator`: a Gymnasium environment with a settable state as a batched simulator;
  `SetStateOnReset`, `ScalarAction`, `stays_inside`, `terminated_success`, `entry_step`: closed
  loops on unmodified environments.
- `CascadePolicy`: a cascade flown frame by frame (outer every N frames, inner every frame);
  `load_policy(path)`: a saved cascade or controller file back as its policy.
- `AutomatonPolicy`, `run_automaton`, `AutomatonReport`, `plot_automaton_runs`: the same for
  controllers with memory (automaton objectives); the shield takes them too.

Imports redax, numpy and gymnasium (never the environments).
"""

from controllers.automaton_loop import AutomatonReport, run_automaton
from controllers.automaton_plots import plot_automaton_runs
from controllers.automaton_policy import AutomatonPolicy
from controllers.cascade_policy import CascadePolicy
from controllers.gym_simulator import GymSimulator
from controllers.gym_tasks import (
    ScalarAction,
    SetStateOnReset,
    StatesInTurn,
    entry_step,
    stays_inside,
    terminated_success,
)
from controllers.hold import HoldAction
from controllers.load import load_policy
from controllers.plots import plot_landings, plot_validation
from controllers.policy import ControllerPolicy
from controllers.shield import ControllerShield
from controllers.validate import (
    Failure,
    ValidationReport,
    sample_winning,
    survived,
    validate,
    validate_from_reset,
)

__all__ = [
    "AutomatonPolicy", "AutomatonReport", "plot_automaton_runs", "run_automaton",
    "ControllerPolicy", "ControllerShield", "Failure", "HoldAction", "ValidationReport",
    "plot_landings", "plot_validation", "sample_winning", "validate", "validate_from_reset",
    "GymSimulator", "ScalarAction", "SetStateOnReset", "StatesInTurn", "entry_step",
    "stays_inside", "survived", "terminated_success", "CascadePolicy", "load_policy",
]
