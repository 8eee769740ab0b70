"""From a discrete (BDD) controller to a continuous Gymnasium policy.

An observation `o` becomes a controller state point `x = obs_map(o)`, quantized into its cell
`c_i = clip(floor((x_i - lb_i) / (ub_i - lb_i) * m_i), 0, m_i - 1)` (periodic states wrapped into
`[lb_i, ub_i)` first, exactly as `Space.index`). The policy returns `action_map(u)` for one input
of `allowed(c) = {u : (c, u) in allowed}`; `level(c) = min {k : c in B_k}`.

Choices among `allowed(c)`:
- "progress": the controller's own level-based choice. In a reach controller every allowed input
  of a level-k cell robustly leads into `B_{k-1}` and into no smaller basin (an input leading
  robustly into `B_{k-2}` would put the cell in `cpre(B_{k-2}) ⊆ B_{k-1}`, at level k-1), so the
  worst-case successor level is exactly k-1 for all of them: they tie, and the first is taken.
  At a target cell (level 0) the controller's own preference applies: it only allows inputs
  that keep the state winning where there are any.
- "first": the first allowed input in the order of `controller.inputs()` (same as "progress").
- "random": uniform among the allowed inputs, from a generator seeded with `seed`.
- a callable `choice(observation, candidates) -> index into candidates` (or one of them, a
  `{u: value}` dict), given the allowed inputs as `{u: value}` dicts.

Lookups go through dense tables over the grid when it has at most `max_cells` cells (vectorized
for batches), otherwise through the BDDs, with the result cached per cell.

Actions: `action_map(u)` for each input, checked against `action_space` when one is given. An
environment that acts in other units than the controls declares its map as
`env.unwrapped.action_of_controls({u: value}) -> action`; `ControllerPolicy.for_env(c, env)`
uses it and the environment's action space.

Pickling (for `SubprocVecEnv` with spawn or forkserver, or `multiprocessing`): a policy ships
its dense tables, and `controller` is None in the copy (the tables decide); a policy on BDD
lookups ships its controller as a saved bundle, loaded into a fresh manager by the copy. The
CUDD manager itself never crosses a process. `obs_map` and `choice` callables must pickle
(module-level functions; `cloudpickle`, which SB3 uses, also takes closures).
"""

from __future__ import annotations

import copy
import math
import os
import tempfile
import weakref
from collections.abc import Callable, Mapping, Sequence
from typing import SupportsInt, TypedDict, Unpack

import gymnasium
import numpy as np
import numpy.typing as npt

from redax import ControllerError, MemorylessController, OutOfDomainError, SizeError, Space
from redax.synthesis.controller_files import load_controller, save_controller

ObsMap = Mapping[str, int] | Sequence[int] | Callable[[np.ndarray], np.ndarray] | None
ActionMap = Callable[[Mapping[str, float]], npt.ArrayLike] | None
Choice = str | Callable[[np.ndarray, list[dict[str, float]]], SupportsInt | Mapping[str, float]]
FallbackAction = npt.ArrayLike | Callable[[np.ndarray], npt.ArrayLike] | None
Tables = tuple[np.ndarray, np.ndarray, np.ndarray]


class PolicyOptions(TypedDict, total=False):
    """The keyword options of `ControllerPolicy` that `ControllerPolicy.for_env` and
    `controllers.load_policy` pass on (see the class for their meaning)."""

    choice: Choice
    seed: int | None
    on_outside: str
    fallback_action: FallbackAction
    max_cells: int


class LoadOptions(PolicyOptions, total=False):
    """The keyword options of `controllers.load_policy` for a saved controller: those of
    `PolicyOptions`, the observation map and the action space."""

    obs_map: ObsMap
    action_space: gymnasium.spaces.Space | None


# dense tables per controller and cell budget, shared by every policy / shield built on it
_TABLES: weakref.WeakKeyDictionary[MemorylessController, dict[int, Tables]] = \
    weakref.WeakKeyDictionary()

OUT_OF_DOMAIN = "out_of_domain"
MAX_FLAT_CELLS = 1 << 62
"""The most cells a policy numbers by one int64 flat index."""
NOT_WINNING = "not_winning"


class ControllerPolicy:
    """A continuous policy `observation -> action` refined from a `MemorylessController`.

    Parameters:
        controller: the discrete controller (`GameResult.controller`).
        obs_map: how observations give the controller's states: None (observation entries in the
            controller's state order), `{state: observation index}`, a sequence of observation
            indices in state order, or a callable mapping an `(N, d)` batch to `(N, n_states)`.
        action_map: `{u: value} -> environment action`; None takes the controller's own
            `action_of` (the map given to `synthesize_controller`), and without one the control
            values in the controller's control order. Called once per control combination.
            Where `action_space` is `Discrete` (shape `()`), one-entry actions become its
            integers.
        choice: "progress", "first", "random" or a callable (see the module docstring).
        seed: seed of the "random" choice.
        on_outside: "raise" (`OutOfDomainError` outside the state spaces, `ControllerError`
            outside the winning set) or "fallback" (return `fallback_action`, flagged in
            `last_info["fallback"]`).
        fallback_action: an action, or a callable `observation -> action`, for "fallback".
        action_space: a Gymnasium space every mapped action is checked against (optional);
            actions then come in its dtype.
        max_cells: largest grid served by dense lookup tables.
    """

    def __init__(self, controller: MemorylessController, obs_map: ObsMap = None,
                 action_map: ActionMap = None, *, choice: Choice = "progress",
                 seed: int | None = None, on_outside: str = "raise",
                 fallback_action: FallbackAction = None,
                 action_space: gymnasium.spaces.Space | None = None,
                 max_cells: int = 4_000_000) -> None:
        if on_outside not in ("raise", "fallback"):
            raise ControllerError(f"on_outside must be 'raise' or 'fallback', got {on_outside!r}")
        if on_outside == "fallback" and fallback_action is None:
            raise ControllerError("on_outside='fallback' needs a fallback_action")
        if not callable(choice) and choice not in ("progress", "first", "random"):
            raise ControllerError(f"choice must be 'progress', 'first', 'random' or a callable, "
                                  f"got {choice!r}")
        if not controller.levels:
            raise ControllerError("the controller has no winning states")
        self.controller: MemorylessController | None = controller
        self._bundle: bytes | None = None  # the saved controller, made by the first pickle
        self.state_names = list(controller.states)
        self.control_names = list(controller.controls)
        self.shape = controller.shape
        self.choice = choice
        self.on_outside = on_outside
        self.rng = np.random.default_rng(seed)
        self.inputs = controller.inputs()
        self.actions = self._map_actions(action_map, action_space)
        self.fallback_action = fallback_action
        self._obs_map = self._resolve_obs_map(obs_map)
        self._axes = [_Axis(controller.states[x], controller.prec[x]) for x in self.state_names]
        self.ncells = math.prod(self.shape)
        if self.ncells > MAX_FLAT_CELLS:
            raise SizeError(f"the controller's state grid {' x '.join(map(str, self.shape))} has "
                            f"{self.ncells:.3g} cells, more than the 2^62 a 64-bit flat cell "
                            "index numbers: synthesize with fewer bits")
        self._strides = [math.prod(self.shape[k + 1:]) for k in range(len(self.shape))]
        self._key_of = {self._key(u): j for j, u in enumerate(self.inputs)}
        self.dense = self.ncells <= max_cells
        self._cache: dict[int, tuple[int, np.ndarray, int]] = {}
        if self.dense:
            self._build_tables(controller, max_cells)
        self.last_info: dict[str, object] = {}

    @classmethod
    def for_env(cls, controller: MemorylessController, env: gymnasium.Env,
                obs_map: ObsMap = None, **options: Unpack[PolicyOptions]) -> ControllerPolicy:
        """The policy for `env`: its action space, and the map it declares from controls to
        its actions (`env.unwrapped.action_of_controls`; the control values themselves where
        it declares none). `options` are the constructor's keyword options."""
        declared = getattr(env.unwrapped, "action_of_controls", None)
        return cls(controller, obs_map, declared, action_space=env.action_space, **options)

    # ------------------------------------------------------------------ set-up
    def _map_actions(self, action_map: ActionMap, action_space: gymnasium.spaces.Space | None
                     ) -> np.ndarray:
        if action_map is None and self.controller is not None:
            action_map = self.controller.action_of
        rows = []
        for u in self.inputs:
            a = np.array([u[n] for n in self.control_names], dtype=float) if action_map is None \
                else np.asarray(action_map(dict(u)), dtype=float)
            rows.append(a.reshape(-1))
        if len({r.shape for r in rows}) != 1:
            raise ControllerError("action_map returned actions of different shapes")
        actions = np.stack(rows)
        self.discrete = action_space is not None and \
            getattr(action_space, "shape", None) == () and actions.shape[1] == 1
        if self.discrete:  # Discrete: one integer per input, not a one-entry array
            actions = actions[:, 0]
            if not np.all(actions == np.round(actions)):
                raise ControllerError(f"a Discrete action space takes integers; the actions are "
                                      f"{actions.tolist()}")
        if action_space is not None:
            for u, a in zip(self.inputs, actions, strict=True):
                if action_space.contains(a.astype(action_space.dtype)):
                    continue
                if action_map is None:
                    raise ControllerError(
                        f"the control values {u} = {a.tolist()} are not in the action space "
                        f"{action_space}: the environment's actions are not its controls. Use "
                        "ControllerPolicy.for_env(controller, env), which applies the map the "
                        "environment declares (env.unwrapped.action_of_controls), or give "
                        "action_map={u: value} -> action")
                raise ControllerError(f"action_map({u}) = {a.tolist()} is not in the action "
                                      f"space {action_space}")
            if action_space.dtype is not None:
                actions = actions.astype(action_space.dtype)
        actions.setflags(write=False)
        return actions

    def _resolve_obs_map(self, obs_map: ObsMap) -> Callable[[np.ndarray], np.ndarray]:
        n = len(self.state_names)
        if obs_map is None:
            return _Columns(self.state_names, None)
        if callable(obs_map):
            return _Mapped(obs_map, n)
        if isinstance(obs_map, Mapping):
            missing = [x for x in self.state_names if x not in obs_map]
            if missing:
                raise ControllerError(f"obs_map misses the states {missing}")
            cols = [int(obs_map[x]) for x in self.state_names]
        else:
            cols = [int(i) for i in obs_map]
            if len(cols) != n:
                raise ControllerError(f"obs_map lists {len(cols)} indices for {n} states")
        return _Columns(self.state_names, np.array(cols))

    def _key(self, u: Mapping[str, float]) -> tuple[float, ...]:
        return tuple(u[n] for n in self.control_names)

    def _lookup(self) -> MemorylessController:
        """The controller the BDD lookups go through."""
        if self.controller is None:
            raise ControllerError("this copy of the policy holds no controller (a pickled copy "
                                  "of a dense policy looks up its tables only)")
        return self.controller

    def _build_tables(self, c: MemorylessController, max_cells: int) -> None:
        per = _TABLES.setdefault(c, {})
        if max_cells not in per:
            level = c.level_table(max_cells).reshape(-1)
            allowed = c.allowed_table(max_cells).reshape(self.ncells, -1)
            allowed &= (level >= 0)[:, None]
            best = np.argmax(allowed, axis=1).astype(np.int32)
            best[~allowed.any(axis=1)] = -1  # the "progress" / "first" choice of every cell
            for t in (level, allowed, best):
                t.setflags(write=False)
            per[max_cells] = (level, allowed, best)
        self._level, self._allowed, self._best = per[max_cells]

    # ------------------------------------------------------------------ quantization
    def states_of(self, obs: np.ndarray) -> np.ndarray:
        """The controller state points `(N, n_states)` of an observation batch `(N, d)`."""
        return self._obs_map(np.asarray(obs, dtype=float))

    def cells(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat cell indices `(N,)` of an observation batch and the mask of those inside the
        state spaces (the flat index is 0 where outside)."""
        x = self.states_of(np.atleast_2d(obs))
        flat = np.zeros(len(x), dtype=np.int64)
        inside = np.ones(len(x), dtype=bool)
        for k, (ax, stride) in enumerate(zip(self._axes, self._strides, strict=True)):
            idx, ok = ax.index(x[:, k])
            flat += idx * stride
            inside &= ok
        return np.where(inside, flat, 0), inside

    def _cell_scalar(self, obs: np.ndarray) -> int:
        """Flat cell index of one observation, -1 outside the state spaces."""
        x = self._obs_map(obs.reshape(1, -1))[0].tolist()
        flat = 0
        for v, ax, stride in zip(x, self._axes, self._strides, strict=True):
            i = ax.index_scalar(v)
            if i < 0:
                return -1
            flat += i * stride
        return flat

    def cell_tuple(self, flat: int) -> tuple[int, ...]:
        """Cell indices (one per state) of a flat cell index."""
        out = []
        for stride in self._strides:
            i, flat = divmod(flat, stride)
            out.append(i)
        return tuple(out)

    # ------------------------------------------------------------------ per-cell data
    def _entry(self, flat: int) -> tuple[int, np.ndarray | None, int]:
        """(level, allowed input indices, first allowed input index or -1) of a cell; level -1
        outside the winning set. Dense tables leave the allowed indices None (see `_allowed_of`)."""
        if self.dense:
            return int(self._level[flat]), None, int(self._best[flat])
        got = self._cache.get(flat)
        if got is None:
            got = self._cache[flat] = self._bdd_entry(flat)
        return got

    def _allowed_of(self, flat: int, entry: tuple[int, np.ndarray | None, int]) -> np.ndarray:
        return np.flatnonzero(self._allowed[flat]) if entry[1] is None else entry[1]

    def _bdd_entry(self, flat: int) -> tuple[int, np.ndarray, int]:
        c = self._lookup()
        cell = self.cell_tuple(flat)
        cube = c.state_cube(cell)
        if (c.winning & cube) == c.mgr.false:
            return -1, np.zeros(0, dtype=np.int64), -1
        level = c.level(cell)
        allowed = np.array(sorted(self._key_of[self._key(u)] for u in c.allowed_inputs(cell)),
                           dtype=np.int64)
        return level, allowed, int(allowed[0]) if len(allowed) else -1

    # ------------------------------------------------------------------ decisions
    def _pick(self, obs_row: np.ndarray, flat: int, entry: tuple[int, np.ndarray | None, int]
              ) -> int:
        choice = self.choice
        if isinstance(choice, str) and choice != "random":  # "progress" or "first"
            return entry[2]
        allowed = self._allowed_of(flat, entry)
        if isinstance(choice, str):  # "random"
            return int(allowed[self.rng.integers(len(allowed))])
        candidates = [dict(self.inputs[j]) for j in allowed]
        got = choice(obs_row, candidates)
        if isinstance(got, Mapping):
            key = self._key(got)
            if key not in self._key_of or self._key_of[key] not in allowed:
                raise ControllerError(f"the choice callable returned {got}, which is not one of "
                                      f"the allowed inputs {candidates}")
            return self._key_of[key]
        k = int(got)
        if not 0 <= k < len(candidates):
            raise ControllerError(f"the choice callable returned index {k} for "
                                  f"{len(candidates)} candidates")
        return int(allowed[k])

    def _outside(self, obs_row: np.ndarray, reason: str, flat: int) -> np.ndarray:
        if self.on_outside == "raise":
            if reason == OUT_OF_DOMAIN:
                point = self._obs_map(obs_row.reshape(1, -1))[0].tolist()
                raise OutOfDomainError(f"observation {obs_row.tolist()} (state "
                                       f"{dict(zip(self.state_names, point, strict=True))}) "
                                       "lies outside the controller's state spaces")
            raise ControllerError(f"observation {obs_row.tolist()} lies in cell "
                                  f"{self.cell_tuple(flat)}, which is {reason.replace('_', ' ')}"
                                  " (no allowed input)")
        fb = self.fallback_action
        action = np.array(fb(obs_row) if callable(fb) else fb, dtype=self.actions.dtype)
        return action.reshape(()) if self.actions.ndim == 1 else action.reshape(-1)

    def decide(self, observation: npt.ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One observation -> (action, info). `info`: `fallback` (bool), `reason` (None,
        "out_of_domain" or "not_winning"), `level` (-1 outside), `cell` (tuple or None) and
        `input` (the chosen `{u: value}` or None). Batches: use `decide_batch`."""
        obs = np.asarray(observation, dtype=float).reshape(-1)
        flat = self._cell_scalar(obs)
        entry: tuple[int, np.ndarray | None, int] = (-1, None, -1) if flat < 0 \
            else self._entry(flat)
        level = entry[0]
        info: dict[str, object]
        if level < 0 or entry[2] < 0:
            reason = OUT_OF_DOMAIN if flat < 0 else NOT_WINNING
            action = self._outside(obs, reason, flat)
            info = {"fallback": True, "reason": reason, "level": level,
                    "cell": None if flat < 0 else self.cell_tuple(flat), "input": None}
        else:
            j = self._pick(obs, flat, entry)
            action = self.actions[j].copy()
            info = {"fallback": False, "reason": None, "level": level,
                    "cell": self.cell_tuple(flat), "input": dict(self.inputs[j])}
        self.last_info = info
        return action, info

    def decide_batch(self, observations: npt.ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """An `(N, d)` batch -> (`(N, m)` actions, info of arrays: `fallback` (N,) bool,
        `reason` list, `level` (N,), `input_index` (N,) into `inputs`, -1 where none)."""
        obs = np.asarray(observations, dtype=float)
        if obs.ndim != 2:
            raise ControllerError(f"a batch of observations must be 2-D, got shape {obs.shape}")
        flat, inside = self.cells(obs)
        n = len(obs)
        if self.dense:
            level = np.where(inside, self._level[flat], -1)
            j = np.where(inside, self._best[flat], -1)
            if self.choice == "random":
                allowed = self._allowed[flat] & inside[:, None]
                keys = np.where(allowed, self.rng.random(allowed.shape), -1.0)
                j = np.where(allowed.any(axis=1), np.argmax(keys, axis=1), -1)
            elif callable(self.choice):
                for r in np.flatnonzero(j >= 0):
                    j[r] = self._pick(obs[r], int(flat[r]), self._entry(int(flat[r])))
        else:
            level = np.full(n, -1)
            j = np.full(n, -1)
            for r in np.flatnonzero(inside):
                entry = self._entry(int(flat[r]))
                level[r] = entry[0]
                if entry[0] >= 0 and entry[2] >= 0:
                    j[r] = self._pick(obs[r], int(flat[r]), entry)
        actions = np.empty((n, *self.actions.shape[1:]), dtype=self.actions.dtype)
        good = j >= 0
        actions[good] = self.actions[j[good]]
        reasons: list[str | None] = [None] * n
        for r in np.flatnonzero(~good):
            reason = OUT_OF_DOMAIN if not inside[r] else NOT_WINNING
            reasons[r] = reason
            actions[r] = self._outside(obs[r], reason, int(flat[r]))
        info: dict[str, object] = {"fallback": ~good, "reason": reasons, "level": level,
                                   "input_index": j}
        self.last_info = info
        return actions, info

    def __call__(self, observation: npt.ArrayLike) -> np.ndarray:
        """The action for one observation `(d,)` or the actions `(N, m)` of a batch `(N, d)`."""
        obs = np.asarray(observation, dtype=float)
        if obs.ndim >= 2:
            return self.decide_batch(obs.reshape(len(obs), -1))[0]
        return self.decide(obs)[0]

    def predict(self, observation: npt.ArrayLike, state: tuple[np.ndarray, ...] | None = None,
                episode_start: npt.ArrayLike | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Stable-Baselines3's `predict`: `(action(s), state)`; the policy is memoryless, so
        `state` is returned unchanged, and `choice` (not `deterministic`) decides."""
        return self(observation), state

    # ------------------------------------------------------------------ queries
    def is_winning(self, observation: npt.ArrayLike) -> np.ndarray | bool:
        """Whether the cell of an observation (or of each row of a batch) is winning."""
        obs = np.asarray(observation, dtype=float)
        flat, inside = self.cells(obs)
        win = np.array([inside[r] and self._entry(int(flat[r]))[0] >= 0
                        for r in range(len(flat))], dtype=bool)
        return win if obs.ndim >= 2 else bool(win[0])

    def allowed_indices(self, observation: npt.ArrayLike) -> np.ndarray:
        """Indices into `inputs` / `actions` of the inputs allowed at one observation (empty
        outside the winning set or the domain)."""
        flat = self._cell_scalar(np.asarray(observation, dtype=float).reshape(-1))
        if flat < 0:
            return np.zeros(0, dtype=np.int64)
        entry = self._entry(flat)
        return self._allowed_of(flat, entry) if entry[0] >= 0 else np.zeros(0, dtype=np.int64)

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict[str, object]:
        """The policy without its CUDD manager: the dense tables, or the controller as a
        saved bundle (bytes) when lookups go through the BDDs. The bundle is made once and
        kept: the controller never changes, so later pickles (and pickles of the copies)
        reuse it."""
        if not self.dense and self._bundle is None:
            self._bundle = _bundle_of(self._lookup())
        state = dict(self.__dict__)
        state["controller"] = None
        state["_cache"] = {}
        return state

    def __deepcopy__(self, memo: dict[int, object]) -> ControllerPolicy:
        """A copy with its own random generator and cache, sharing what never changes: the
        controller, its read-only tables and actions (so Gymnasium's recorded wrapper
        arguments copy in O(1))."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)  # not copy.copy: that pickles (__getstate__)
        new.rng = copy.deepcopy(self.rng, memo)
        new._cache = dict(self._cache)
        new.last_info = {}
        return new

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        if isinstance(self._bundle, bytes):  # None: the dense tables decide
            self.controller = _controller_of(self._bundle)

    def __repr__(self) -> str:
        mode = "dense" if self.dense else "bdd"
        return (f"ControllerPolicy(states={self.state_names}, inputs={len(self.inputs)}, "
                f"choice={self.choice!r}, lookup={mode!r}, on_outside={self.on_outside!r})")


class _Columns:
    """The observation map picking columns `idx` (None: all, in state order) of a batch."""

    def __init__(self, names: list[str], idx: np.ndarray | None) -> None:
        self.names, self.idx = list(names), idx

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.idx is not None:
            return obs[:, self.idx]
        if obs.shape[1] != len(self.names):
            raise ControllerError(f"observations have {obs.shape[1]} entries but the controller "
                                  f"has {len(self.names)} states {self.names}; give an obs_map")
        return obs


class _Mapped:
    """A user's observation map, its result as an `(N, n)` float batch."""

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray], n: int) -> None:
        self.fn, self.n = fn, n

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(self.fn(obs), dtype=float).reshape(len(obs), self.n)


def _bundle_of(controller: MemorylessController) -> bytes:
    """The saved bundle of a controller, as bytes (as `save_controller` writes it)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "controller.redax")
        save_controller(path, controller, **getattr(controller, "meta", {}))
        with open(path, "rb") as fh:
            return fh.read()


def _controller_of(bundle: bytes) -> MemorylessController:
    """The controller of a saved bundle, in a fresh manager."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "controller.redax")
        with open(path, "wb") as fh:
            fh.write(bundle)
        return load_controller(path)


class _Axis:
    """The quantizer of one state variable at the controller's precision: `Space.quantize`,
    the formula of the abstraction's cells, with points outside the space flagged."""

    def __init__(self, space: Space, bits: int) -> None:
        self.space, self.bits = space, bits

    def index(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.space.quantize(v, self.bits)

    def index_scalar(self, v: float) -> int:
        idx, ok = self.index(np.array([v], dtype=float))
        return int(idx[0]) if ok[0] else -1
