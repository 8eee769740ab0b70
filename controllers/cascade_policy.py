"""A frame-rate policy flying a cascade: an outer controller every N frames, an inner one every
frame.

Every `period` frames the outer controller (a `MemorylessController` over the slow states and
the current reference `r`) picks its inputs at the observed slow state: among the allowed ones
the first that keeps the reference (`rn = r`), otherwise the first, in the order of
`controller.inputs()` (least slow input first). For the next `period` frames the inner
controller of the step `r -> rn` picks the least-cost allowed fast input of the observed fast
state's cell, exactly the rule its envelopes were computed for (`redax.pipeline.cascade`); then
`r := rn`.

The policy's memory is one row of floats per environment, SB3's `state`:
`[r, rn, outer input index, frame in the step, idle, predicted observation...]`. With a
`free_flight(observation, action) -> next observation` model, the policy compares every
observation with the model's prediction from the previous one; once they differ by more than
`tolerance` (the ground pushed back: a touchdown), it goes idle and returns `idle_action` for
the rest of the episode. Outside the winning sets it returns `idle_action` too. `last_info`
says what each frame did: `source` and `target` (the step's references), `outer` (its outer
input), `frame` (the frame of the step the action is for), `idle`, `fallback` and `reason`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import cast

import numpy as np
import numpy.typing as npt

from controllers.policy import ControllerPolicy
from controllers.validate import sample_winning
from redax import ControllerError, MemorylessController
from redax.core.types import JSONObject

FreeFlight = Callable[[np.ndarray, np.ndarray], np.ndarray]
ActionOf = Callable[[Mapping[str, float], Mapping[str, float]], np.ndarray]
InputCost = Callable[[Mapping[str, float]], float]
_R, _RN, _Q, _K, _IDLE, _PRED = range(6)


class InnerTable:
    """The least-cost allowed input of every cell of an inner controller, as a dense table
    (-1 outside its winning set)."""

    def __init__(self, controller: MemorylessController, cost: InputCost) -> None:
        self.spaces = [(s, controller.prec[x]) for x, s in controller.states.items()]
        self.shape = controller.shape
        allowed = controller.allowed_table().reshape(-1, len(controller.inputs()))
        allowed &= controller.dense(controller.winning).reshape(-1)[:, None]
        costs = np.array([cost(u) for u in controller.inputs()], dtype=float)
        keyed = np.where(allowed, costs[None, :], np.inf)
        self.best = np.where(allowed.any(axis=1), np.argmin(keyed, axis=1), -1).astype(np.int16)
        self.inputs = controller.inputs()

    def flat(self, point: np.ndarray) -> int:
        """The flat cell index of a point of the fast states (-1 outside the spaces)."""
        flat = 0
        for (space, bits), v, m in zip(self.spaces, point, self.shape, strict=True):
            idx, ok = space.quantize(np.array([v], dtype=float), bits)
            if not ok[0]:
                return -1
            flat = flat * m + int(idx[0])
        return flat

    def pick(self, point: np.ndarray) -> int:
        """The index into `inputs` of the input at a point (-1: none)."""
        flat = self.flat(point)
        return -1 if flat < 0 else int(self.best[flat])


def prefer_stay(observation: np.ndarray, candidates: Sequence[Mapping[str, float]]) -> int:
    """Among the outer candidates, the first keeping the reference (`rn` equal to the state's
    `r`, the observation's last entry), else the first."""
    r = float(observation[-1])
    for j, u in enumerate(candidates):
        if float(u["rn"]) == r:
            return j
    return 0


class CascadePolicy:
    """The frame-rate policy of a cascade (module docstring).

    Parameters:
        outer: the outer controller over `slow + ("r",)`, inputs `slow_input` and `rn`.
        inner: `{(source, target): MemorylessController}` over the fast states, one per step
            kind the outer loop may command.
        references: the reference names in index order (the outer `r` and `rn` values index
            it); `initial` names the pseudo-reference after a reset (index len(references)).
        period: frames per outer step.
        slow, fast: observation indices of the slow and fast states.
        action_of: `(outer input {u: value}, inner input {s: value}) -> action`.
        idle_action: the action outside the winning sets and after the model stops holding.
        cost: the inner input cost the envelopes were computed with.
        start_box: the fast states' box (`{name: (lo, hi)}`) assumed at the initial reference.
        free_flight, tolerance: see the module docstring.

    `meta` holds the saved file's metadata on a policy `controllers.load_policy` made.
    """

    meta: JSONObject

    def __init__(self, outer: MemorylessController,
                 inner: Mapping[tuple[str, str], MemorylessController],
                 references: Sequence[str], initial: str, period: int,
                 slow: Sequence[int], fast: Sequence[int],
                 action_of: ActionOf, idle_action: np.ndarray, cost: InputCost,
                 start_box: Mapping[str, tuple[float, float]],
                 free_flight: FreeFlight | None = None, tolerance: float = 1e-9) -> None:
        if period < 1:
            raise ControllerError(f"period must be at least one frame, got {period}")
        self.names = [*references, initial]
        self.period = int(period)
        self.slow, self.fast = list(slow), list(fast)
        self.outer = ControllerPolicy(outer, choice=prefer_stay, on_outside="fallback",
                                      fallback_action=np.full(len(outer.controls), np.nan),
                                      max_cells=0)
        self.tables = {(self.names.index(s), self.names.index(t)): InnerTable(c, cost)
                       for (s, t), c in inner.items()}
        self.action_of = action_of
        self.idle_action = np.asarray(idle_action, dtype=float)
        fast_names = list(next(iter(inner.values())).states)
        self.start_lo = np.array([start_box[x][0] for x in fast_names])
        self.start_hi = np.array([start_box[x][1] for x in fast_names])
        self.free_flight = free_flight
        self.tolerance = float(tolerance)
        self.width = _PRED + (0 if free_flight is None else len(self.slow) + len(self.fast))
        self._state = self.initial_state()
        self.last_info: dict[str, object] = {}

    # ------------------------------------------------------------------ memory
    def initial_state(self, n: int | None = None) -> np.ndarray:
        """The memory after a reset: at the initial reference, at frame 0, active."""
        row = np.full(self.width, np.nan)
        row[_R], row[_K], row[_IDLE] = len(self.names) - 1, 0, 0
        return row.copy() if n is None else np.tile(row, (n, 1))

    def reset(self) -> None:
        """Forget the episode (for `__call__`)."""
        self._state = self.initial_state()

    # ------------------------------------------------------------------ queries
    def is_winning(self, observation: npt.ArrayLike) -> bool:
        """Whether a start lies in the cascade's winning set: the slow state in the outer basin
        at the initial reference and the fast state in the initial box."""
        obs = np.asarray(observation, dtype=float).reshape(-1)
        fast = obs[self.fast]
        if np.any(fast < self.start_lo) or np.any(fast > self.start_hi):
            return False
        slow = np.append(obs[self.slow], len(self.names) - 1)
        return bool(self.outer.is_winning(slow))

    def winning_starts(self, n: int, seed: int | None = 0, within: np.ndarray | None = None
                       ) -> np.ndarray:
        """`n` observations of winning starts: the slow states uniform in the outer winning
        cells at the initial reference (cells drawn uniformly, `sample_winning`), the fast
        states uniform in the start box, and all of it inside `within` (an `(d, 2)` box of
        observations, such as the environment's region: draws outside are drawn again).
        Empty when nothing wins there."""
        outer = self.outer.controller
        if outer is None:
            raise ControllerError("this copy of the policy holds no outer controller (a "
                                  "pickled copy looks up its saved bundle only)")
        mgr, init = outer.mgr, float(len(self.names) - 1)
        r_cell = outer.states["r"].box_bdd(mgr, "r", (init, init), outer.prec["r"])
        won = mgr.exist(mgr.bits("r", outer.prec["r"]), outer.winning & r_cell)
        width = max(self.slow + self.fast) + 1
        if won == mgr.false:
            return np.zeros((0, width))
        slow = {x: s for x, s in outer.states.items() if x != "r"}
        view = MemorylessController(mgr, slow, {}, {x: outer.prec[x] for x in slow}, won,
                                    [won], "safety")
        rng = np.random.default_rng(seed)
        kept: list[np.ndarray] = []
        for _ in range(100):
            obs = np.zeros((n, width))
            obs[:, self.slow] = sample_winning(view, n, rng, min_level=0)
            obs[:, self.fast] = rng.uniform(self.start_lo, self.start_hi,
                                            size=(n, len(self.fast)))
            if within is not None:
                box = np.asarray(within, dtype=float)[:width]
                obs = obs[np.all((box[:, 0] <= obs) & (obs <= box[:, 1]), axis=1)]
            kept.append(obs)
            if sum(map(len, kept)) >= n:
                return np.concatenate(kept)[:n]
        raise ControllerError(f"fewer than {n} of 100 x {n} winning starts lie inside {within}")

    # ------------------------------------------------------------------ acting
    def step(self, observation: npt.ArrayLike, memory: npt.ArrayLike
             ) -> tuple[np.ndarray, np.ndarray]:
        """One frame: the action for one observation and the memory after it."""
        obs = np.asarray(observation, dtype=float).reshape(-1)
        mem = np.array(memory, dtype=float)
        info: dict[str, object] = {"fallback": False, "reason": None}
        if not mem[_IDLE] and self.free_flight is not None and not np.isnan(mem[_PRED]):
            if np.max(np.abs(obs - mem[_PRED:])) > self.tolerance:
                mem[_IDLE], info["reason"] = 1, "model_left"
        if not mem[_IDLE] and mem[_K] == 0:
            slow = np.append(obs[self.slow], mem[_R])
            choice, outer_info = self.outer.decide(slow)
            if outer_info["fallback"]:
                mem[_IDLE], info["reason"], info["fallback"] = 1, "not_winning", True
            else:
                chosen = cast(dict[str, float], outer_info["input"])  # set where no fallback
                mem[_RN], mem[_Q] = choice[-1], self.outer.inputs.index(chosen)
        action = self.idle_action
        info.update(source=self.names[int(mem[_R])], frame=int(mem[_K]))
        if not mem[_IDLE]:
            info["target"] = self.names[int(mem[_RN])]
            info["outer"] = dict(self.outer.inputs[int(mem[_Q])])
            table = self.tables[int(mem[_R]), int(mem[_RN])]
            j = table.pick(obs[self.fast])
            if j < 0:
                mem[_IDLE], info["reason"], info["fallback"] = 1, "not_winning", True
            else:
                action = np.asarray(self.action_of(self.outer.inputs[int(mem[_Q])],
                                                   table.inputs[j]), dtype=float)
                mem[_K] += 1
                if mem[_K] == self.period:
                    mem[_R], mem[_K] = mem[_RN], 0
        if self.free_flight is not None:
            mem[_PRED:] = np.nan if mem[_IDLE] else self.free_flight(obs, action)
        info["idle"] = bool(mem[_IDLE])
        self.last_info = info
        return np.array(action, dtype=float), mem

    def __call__(self, observation: npt.ArrayLike) -> np.ndarray:
        """The action for one observation, keeping the memory inside (call `reset()` between
        episodes)."""
        action, self._state = self.step(observation, self._state)
        return action

    def predict(self, observation: npt.ArrayLike, state: npt.ArrayLike | None = None,
                episode_start: npt.ArrayLike | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, np.ndarray]:
        """Stable-Baselines3's `predict`: `(actions, state)` for one observation `(d,)` or a
        batch `(N, d)`; `state` is the memory (None: fresh), rows with `episode_start` set
        start afresh."""
        obs = np.asarray(observation, dtype=float)
        batch = obs.reshape(-1, obs.shape[-1])
        n = len(batch)
        mem = self.initial_state(n) if state is None else np.array(state, dtype=float).reshape(
            n, self.width)
        if episode_start is not None:
            fresh = np.asarray(episode_start, dtype=bool).reshape(-1)
            mem[fresh] = self.initial_state()
        actions = []
        for i in range(n):
            a, mem[i] = self.step(batch[i], mem[i])
            actions.append(a)
        out = np.stack(actions)
        if obs.ndim == 1:
            return out[0], mem[0]
        return out, mem

    def __repr__(self) -> str:
        return (f"CascadePolicy(references={self.names[:-1]}, period={self.period}, "
                f"steps={len(self.tables)})")

