"""Closed-loop validation: run a policy on the real environment and report what happened.

Initial states are drawn uniformly from the winning set `W` of a controller: a cell uniformly
among the winning cells (exactly, by descending the BDD of `W` with the model count of each
cofactor, `P(b = 1) = |W[b := 1]| / |W|`, never enumerating cells), then a point uniformly in
that cell. For reach controllers the target cells (level 0) are left out by default: a run
starting there has met the specification at time 0, which an environment, checking termination
after each step, cannot report. Each episode starts with `env.reset(options={"state": s})` and
runs until the environment terminates or truncates or `max_steps` steps have passed. A run
succeeds when it terminates with `info["success"]`. For a sound reach controller every run from
`W` must succeed within the level of its first cell (`<=` the game's number of steps).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import gymnasium
import numpy as np
import numpy.typing as npt

from redax import ControllerError, MemorylessController, RedaxError
from redax.core.bdd import Node
from redax.core.progress import progress_bar
from redax.synthesis.memory import AutomatonController

Policy = Callable[[np.ndarray], npt.ArrayLike]
"""`policy(observation) -> action`: a `ControllerPolicy`, `CascadePolicy`, any callable."""
Reached = Callable[[Mapping[str, object]], bool]
"""`reached(info)`: an environment step's info says the controller's target was reached."""
Success = Callable[[np.ndarray, bool, bool, Mapping[str, object]], bool]
"""`success(trajectory, terminated, truncated, info)`: did a run succeed (for tasks whose
environment sets no `info["success"]`)."""


def survived(trajectory: np.ndarray, terminated: bool, truncated: bool,
             info: Mapping[str, object]) -> bool:
    """The `Success` of a task won by lasting: the run reached the time limit (truncated)
    without terminating (CartPole-v1's pole up for 500 steps)."""
    return bool(truncated and not terminated)


@dataclass
class Failure:
    """A run that did not succeed: why, from where, and everything it visited."""

    episode: int
    reason: str
    initial_state: np.ndarray
    trajectory: np.ndarray
    actions: np.ndarray
    started_winning: bool
    initial_level: int


@dataclass
class ValidationReport:
    """What `validate` returns. `steps` holds the length of every run (environment steps),
    `steps_to_target` that of the successful ones; `reasons[i]` is the termination reason of
    run i: the environment's `info["reason"]` where it gives one; otherwise "truncated" (its
    time limit), "ended" (it terminated and gave no reason), "max_steps" (the cap of `validate`
    came first) or "policy: ..." (the policy raised, or fell back outside its winning set)."""

    episodes: int
    successes: int
    steps: list[int]
    steps_to_target: list[int]
    reasons: list[str | None]
    initial_states: np.ndarray
    started_winning: np.ndarray
    initial_levels: np.ndarray
    trajectories: list[np.ndarray]
    failures: list[Failure] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0

    @property
    def mean_steps_to_target(self) -> float:
        return float(np.mean(self.steps_to_target)) if self.steps_to_target else float("nan")

    @property
    def all_met_spec(self) -> bool | None:
        """Every run that started in the winning set succeeded; None (not applicable) when no
        run started there, where the claim would hold only vacuously."""
        if not np.any(self.started_winning):
            return None
        return not any(f.started_winning for f in self.failures)

    def summary(self) -> str:
        """One line: successes, rate, mean steps, and the failure reasons with their counts."""
        counts: dict[str, int] = {}
        for f in self.failures:
            counts[f.reason] = counts.get(f.reason, 0) + 1
        met = self.all_met_spec
        return (f"{self.successes}/{self.episodes} succeeded ({100 * self.success_rate:.1f}%), "
                f"mean steps to target {self.mean_steps_to_target:.2f}, failures {counts}, "
                f"all_met_spec={'n/a (no start was winning)' if met is None else met}")


def sample_winning(controller: MemorylessController | AutomatonController, n: int,
                   rng: np.random.Generator | int | None = None, min_level: int | None = None
                   ) -> np.ndarray:
    """`n` state points `(n, n_states)`, each uniform in a cell drawn uniformly from the
    winning cells of level >= `min_level` (`W minus B_{min_level - 1}`; see the module). The
    default is what `validate` uses: 1 for memoryless reach controllers (the target cells, from
    which a reach run has nothing left to do, left out), 0 otherwise."""
    if min_level is None:
        reach = isinstance(controller, MemorylessController) and controller.kind != "safety"
        min_level = 1 if reach else 0
    rng = np.random.default_rng(rng)
    mgr = controller.mgr
    win = controller.winning & controller.winning_set.valid()
    if min_level > 0:
        win &= ~controller.levels[min(min_level, len(controller.levels)) - 1]
    if win == mgr.false:
        raise ControllerError(f"the controller has no winning cells of level >= {min_level}: "
                              "nothing to sample")
    order = sorted(controller.state_bits, key=mgr.level_of)
    # the cofactors along any path depend only on the bits chosen so far: memoize the counts
    counts: dict[tuple[Node, int], int] = {}

    def count(u: Node, k: int) -> int:
        got = counts.get((u, k))
        if got is None:
            got = counts[u, k] = mgr.count(u, len(order) - k)
        return got

    points = np.empty((n, len(controller.states)))
    for r in range(n):
        u = win
        bits: dict[str, bool] = {}
        for k, b in enumerate(order):
            lo, hi = mgr.let({b: False}, u), mgr.let({b: True}, u)
            c0, c1 = count(lo, k + 1), count(hi, k + 1)
            one = rng.random() * (c0 + c1) >= c0
            bits[b] = bool(one)
            u = hi if one else lo
        for i, (x, space) in enumerate(controller.states.items()):
            p = controller.prec[x]
            idx = space.index_of_bits(tuple(bits[f"{x}_{k}"] for k in range(p)))
            lo_b, hi_b = space.cell_bounds(np.array([idx]), p)
            points[r, i] = rng.uniform(float(lo_b[0]), float(hi_b[0]))
    return points


def _start_level(policy: object, obs: object) -> int:
    """0 where a policy with memory (no `controller`) says its start `is_winning`, else -1."""
    is_winning = getattr(policy, "is_winning", None)
    return 0 if is_winning is not None and is_winning(obs) else -1


def _level(controller: MemorylessController | None, point: np.ndarray) -> int:
    if controller is None:
        return -1
    try:
        cell = controller.cell(point.tolist())
    except RedaxError:
        return -1
    return controller.level(cell) if controller.is_winning(cell) else -1


def validate(env: gymnasium.Env, policy: Policy,
             initial_states: Sequence[Sequence[float]] | np.ndarray | None = None,
             episodes: int = 100, max_steps: int | None = None, seed: int | None = 0,
             winning: MemorylessController | None = None,
             to_env_state: Callable[[np.ndarray], np.ndarray] | None = None,
             from_target: bool = False, progress: bool = False,
             reached: Reached | None = None,
             success: Success | None = None) -> ValidationReport:
    """Run `policy` in closed loop on `env` (a Gymnasium environment) and report.

    initial_states: `(episodes, n_states)` controller state points; by default `episodes`
        points drawn from the winning set of `winning` (default: `policy.controller`), its
        target cells excluded for a reach controller unless `from_target`.
    max_steps: cap on environment steps per run (default: the environment's own limit, with a
        safety cap of 100 000).
    to_env_state: controller state point -> the `options["state"]` the environment takes
        (default: the point itself).
    progress: show a tqdm bar over the episodes.
    reached: `reached(info)` tells from an environment step's info that the controller's target
        was reached (default: the policy saw a target cell, level 0); from then on the policy's
        fallback is allowed (a lander whose target is a touchdown still has to come to rest).
    success: decides a run's success instead of `info["success"]` (see `Success`).
    A policy that raises a redax error (e.g. the state left the winning set) ends the run as a
    failure with reason "policy: <error>"; a fallback decision (`policy.last_info["fallback"]`)
    is recorded the same way but the run goes on.
    """
    if winning is None:
        winning = getattr(policy, "controller", None)
    rng = np.random.default_rng(seed)
    if initial_states is None:
        if winning is None:
            raise ControllerError("give initial_states or a controller (winning=) to sample from")
        reach = winning.kind != "safety" and not from_target
        starts = sample_winning(winning, episodes, rng, min_level=1 if reach else 0)
    else:
        starts = np.atleast_2d(np.asarray(initial_states, dtype=float))
        episodes = len(starts)
    cap = 100_000 if max_steps is None else int(max_steps)
    levels = np.array([_level(winning, s) for s in starts], dtype=np.int64)
    report = ValidationReport(episodes, 0, [], [], [], starts, levels >= 0, levels, [])
    for ep, start in enumerate(progress_bar(starts, desc="closed loop", unit="episode",
                                    disable=not progress, leave=False)):
        state = start if to_env_state is None else np.asarray(to_env_state(start))
        obs, _ = env.reset(seed=int(rng.integers(2**31)), options={"state": state})
        run = _episode(env, policy, obs, cap, strict=True, reached=reached, success=success)
        _record(report, ep, start, int(levels[ep]), run, env)
    return report


def validate_from_reset(env: gymnasium.Env, policy: Policy,
                        episodes: int = 1000, seed: int = 0,
                        winning: MemorylessController | None = None,
                        obs_to_state: Callable[[np.ndarray], np.ndarray] | None = None,
                        max_steps: int | None = None, progress: bool = False,
                        success: Success | None = None) -> ValidationReport:
    """Run `policy` from the environment's own initial-state distribution and report.

    Episode i starts from `env.reset(seed=seed + i)` with no options, as a user's rollout
    would. A start counts as winning when its state (`obs_to_state(obs)`, default the
    observation) lies in the winning set of `winning` (default: `policy.controller`, or, for a
    policy with memory such as `CascadePolicy`, its own `is_winning`). A run succeeds when the
    environment terminates it with `info["success"]`; the policy's own fallback outside the
    winning set is part of the policy here and does not end the run.
    `success(trajectory, terminated, truncated, info)` decides instead, for a task that defines
    success otherwise (a car that terminates at its flag, a pendulum held upright until the
    time limit, `survived` for a task won by reaching its time limit); `trajectory` holds every
    observation of the run.
    """
    if winning is None:
        winning = getattr(policy, "controller", None)
    if episodes < 1:
        raise ControllerError(f"episodes must be >= 1, got {episodes}")
    cap = 100_000 if max_steps is None else int(max_steps)
    report: ValidationReport | None = None
    for ep in progress_bar(range(episodes), desc="closed loop from reset", unit="episode",
                   disable=not progress, leave=False):
        obs, _ = env.reset(seed=int(seed) + ep)
        start = np.asarray(obs, dtype=float) if obs_to_state is None else \
            np.asarray(obs_to_state(np.asarray(obs, dtype=float)), dtype=float)
        if report is None:
            report = ValidationReport(episodes, 0, [], [], [], np.zeros((episodes, len(start))),
                                      np.zeros(episodes, dtype=bool),
                                      np.full(episodes, -1, dtype=np.int64), [])
        level = _level(winning, start) if winning is not None else _start_level(policy, obs)
        report.initial_states[ep] = start
        report.started_winning[ep] = level >= 0
        report.initial_levels[ep] = level
        _record(report, ep, start, level, _episode(env, policy, obs, cap, strict=False,
                                                   success=success), env)
    assert report is not None
    return report


@dataclass
class _Run:
    trajectory: np.ndarray
    actions: list[np.ndarray]
    steps: int
    reason: str | None
    success: bool


def _episode(env: gymnasium.Env, policy: Policy, obs: np.ndarray, cap: int,
             strict: bool, reached: Reached | None = None,
             success: Success | None = None) -> _Run:
    """One closed-loop run from `obs`. `strict`: a fallback decision of the policy before the
    target was reached (level 0, or `reached(info)`) marks the run failed (it left the winning
    set); after that, and without `strict`, only the environment decides."""
    if hasattr(policy, "reset"):
        policy.reset()  # a policy with memory starts every episode afresh
    traj, acts = [np.array(obs, dtype=float)], []
    reason: str | None = None
    met = ok = False
    steps = 0
    while steps < cap:
        try:
            action = policy(obs)
        except RedaxError as exc:
            reason = f"policy: {exc}"
            break
        info_p = getattr(policy, "last_info", None) or {}
        met = met or info_p.get("level") == 0
        if strict and not met and info_p.get("fallback") is True and reason is None:
            reason = f"policy: fallback ({info_p.get('reason')})"
        obs, _, terminated, truncated, info = env.step(action)
        met = met or (reached is not None and bool(reached(info)))
        steps += 1
        acts.append(np.array(action, dtype=float))
        frames = info.get("frame_observations")
        traj.extend(np.asarray(frames, dtype=float) if frames is not None
                    else [np.array(obs, dtype=float)])
        if terminated or truncated:
            won = success(np.stack(traj), terminated, truncated, info) if success else \
                bool(terminated and info.get("success"))
            ok = bool(won) and reason is None
            if reason is None:
                reason = str(info.get("reason") or ("truncated" if truncated else "ended"))
            break
    else:
        reason = reason or "max_steps"
    return _Run(np.stack(traj), acts, steps, reason, ok)


def _record(report: ValidationReport, ep: int, start: np.ndarray, level: int, run: _Run,
            env: gymnasium.Env) -> None:
    report.trajectories.append(run.trajectory)
    report.steps.append(run.steps)
    report.reasons.append(run.reason)
    if run.success:
        report.successes += 1
        report.steps_to_target.append(run.steps)
        return
    shape = tuple(getattr(env.action_space, "shape", None) or ())
    actions = np.stack(run.actions) if run.actions else np.zeros((0, *shape))
    report.failures.append(Failure(ep, run.reason or "unknown", start.copy(), run.trajectory,
                                   actions, level >= 0, level))
