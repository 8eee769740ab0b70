"""The agent's reward with and without the shield: PPO on redax/Dubins-v0 (Stable-Baselines3).

Usage: ``python scripts/bench_shield_sb3.py [--steps 4096] [--episodes 100] [--bits 7]``
(needs the `rl` extra: ``pip install -e '.[rl]'``). It synthesizes the Dubins reach controller,
trains PPO for --steps steps on the normalized environment started in the winning set, once
plain and once under `ControllerShield` (in a 2-process SubprocVecEnv with spawn), evaluates
each with `evaluate_policy` over --episodes episodes (the shielded agent under its shield), and
prints the returns, the intervention share and the wall and CPU seconds as JSON. The controller
itself, as the model, is the reference.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import SubprocVecEnv

import envs
from controllers import ControllerPolicy, ControllerShield, sample_winning
from redax import MemorylessController
from redax.abstraction.samplers import Exhaustive
from redax.models.dubins import dubins_problem, dubins_sound
from redax.pipeline.stages import abstract_problem, synthesize


class WinningStarts:
    """A picklable initial-state distribution: uniform in the controller's winning set."""

    def __init__(self, controller: MemorylessController) -> None:
        self.points = sample_winning(controller, 20_000, rng=0)

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        return self.points[rng.integers(len(self.points))]


def make_env(starts: WinningStarts, policy: ControllerPolicy | None) -> gymnasium.Env:
    env = gymnasium.make("redax/Dubins-v0", initial_state=starts)
    return env if policy is None else ControllerShield(env, policy)


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=4096)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--bits", type=int, default=7)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(1)
    problem = dubins_problem(bits=args.bits)
    comps = abstract_problem(problem, envs.DubinsSimulator(), Exhaustive(), dubins_sound(),
                             progress=False)
    controller = synthesize(problem, comps, progress=False).controller
    policy = ControllerPolicy.for_env(controller, gymnasium.make("redax/Dubins-v0"))
    starts = WinningStarts(controller)
    out: dict = {"steps": args.steps, "episodes": args.episodes, "bits": args.bits}
    ref = evaluate_policy(policy, Monitor(make_env(starts, None)), n_eval_episodes=args.episodes)
    out["controller_as_model"] = {"mean": ref[0], "std": ref[1]}
    for name, shield in (("without_shield", None), ("with_shield", policy)):
        vec = make_vec_env(make_env, n_envs=2, seed=args.seed, vec_env_cls=SubprocVecEnv,
                           vec_env_kwargs={"start_method": "spawn"},
                           env_kwargs={"starts": starts, "policy": shield})
        model = PPO("MlpPolicy", vec, n_steps=512, batch_size=128, seed=args.seed, verbose=0)
        _, wall, cpu = timed(lambda m=model: m.learn(args.steps))
        vec.close()
        eval_env = make_env(starts, shield)
        (returns, lengths), ewall, ecpu = timed(lambda m=model, e=eval_env: evaluate_policy(
            m, Monitor(e), n_eval_episodes=args.episodes, return_episode_rewards=True))
        row = {"mean": float(np.mean(returns)), "std": float(np.std(returns)),
               "reached_target": int(sum(r > 0 for r in returns)), "eval_steps": int(sum(lengths)),
               "train_wall_s": wall, "train_cpu_s": cpu, "eval_wall_s": ewall,
               "eval_cpu_s": ecpu}
        if shield is not None:
            row["eval_interventions"] = eval_env.total_interventions
        out[name] = row
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
