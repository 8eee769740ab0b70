"""Closed-loop runs of a policy with memory against its automaton objective.

Each episode starts with `env.reset(options={"state": s})` and `policy.reset()`, then runs until
the environment terminates or truncates, or `max_steps` steps have passed; for a reach objective
it stops, successfully, when the automaton enters a final state. The automaton run is replayed
from the observations by the referee (`AutomatonController.advance`), not read off the policy.
`visits[i]` counts the entries of run i into accepting automaton states (for a patrol: its laps).
Start states are drawn uniformly from the states that win from the start (`sample_winning`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium
import numpy as np

from controllers.automaton_policy import AutomatonPolicy
from controllers.validate import sample_winning
from redax import RedaxError
from redax.core.progress import progress_bar


@dataclass
class AutomatonReport:
    """What `run_automaton` returns, one entry per episode: the observed trajectory, the
    automaton run (state indices, one per observation), the entries into accepting states, the
    steps taken, and why the run ended (the environment's `info["reason"]`, "policy: ...",
    "accepted" for a reach objective, "truncated", or None at `max_steps`)."""

    episodes: int
    trajectories: list[np.ndarray] = field(default_factory=list)
    runs: list[np.ndarray] = field(default_factory=list)
    visits: list[int] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)
    reasons: list[str | None] = field(default_factory=list)

    @property
    def min_visits(self) -> int:
        """The fewest entries into accepting states of any run."""
        return min(self.visits) if self.visits else 0

    def count(self, reason: str) -> int:
        """How many runs ended for `reason`."""
        return sum(1 for r in self.reasons if r == reason)


def run_automaton(env: gymnasium.Env, policy: AutomatonPolicy,
                  initial_states: np.ndarray | None = None, episodes: int = 200,
                  max_steps: int = 500, seed: int | None = 0, progress: bool = False
                  ) -> AutomatonReport:
    """Run `policy` in closed loop on `env` from `initial_states` (default: `episodes` points
    drawn from the policy's winning starts) and replay its automaton (see the module)."""
    ctrl = policy.controller
    rng = np.random.default_rng(seed)
    starts = sample_winning(ctrl, episodes, rng) if initial_states is None else \
        np.atleast_2d(np.asarray(initial_states, dtype=float))
    accepting = np.array([q in ctrl.automaton.accepting for q in ctrl.automaton.states])
    stop = ctrl.automaton.acceptance == "reach"
    report = AutomatonReport(len(starts))
    for start in progress_bar(starts, desc="closed loop", unit="episode", disable=not progress,
                      leave=False):
        obs, _ = env.reset(seed=int(rng.integers(2**31)), options={"state": start})
        policy.reset()
        traj = [np.array(obs, dtype=float)]
        run = [int(ctrl.start(policy.state_points(obs))[0])]
        reason: str | None = None
        steps = 0
        while steps < max_steps and not (stop and accepting[run[-1]]):
            try:
                action = policy(obs)
            except RedaxError as exc:
                reason = f"policy: {exc}"
                break
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            traj.append(np.array(obs, dtype=float))
            run.append(int(ctrl.advance(run[-1], policy.state_points(obs))[0]))
            if terminated or truncated:
                reason = str(info.get("reason") or ("truncated" if truncated else "ended"))
                break
        if stop and accepting[run[-1]]:
            reason = "accepted"
        q = np.array(run)
        entered = accepting[q] & np.concatenate([[True], ~accepting[q[:-1]]])
        report.trajectories.append(np.stack(traj))
        report.runs.append(q)
        report.visits.append(int(entered.sum()))
        report.steps.append(steps)
        report.reasons.append(reason)
    return report
