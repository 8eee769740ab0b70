"""Load a saved controller and roll it out in the environment it was synthesized for.

The controller file (written by scripts/dubins.py or scripts/lunar_lander.py) records its
environment, the environment's options and the controller period; this program rebuilds the
policy, runs --episodes closed-loop episodes from random winning states, prints the report, and
with --gif writes the first --gif-episodes episodes as an animated GIF.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

import gymnasium
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import closed_loop_summary, run_main  # noqa: E402
from flags import new_file, whole  # noqa: E402

import envs  # noqa: E402,F401  (registers the environments)
from controllers import ControllerPolicy, HoldAction, validate  # noqa: E402
from envs import paper_to_action  # noqa: E402
from redax.errors import PersistError  # noqa: E402
from redax.examples import dubins_action  # noqa: E402
from redax.lander import lander_action  # noqa: E402
from redax.persist import load_controller  # noqa: E402


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("controller", help="a controller file (controller.redax)")
    p.add_argument("--episodes", type=whole(1), default=20,
                   help="closed-loop episodes from random winning states (default: 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial states (default: 0)")
    p.add_argument("--gif", default=None, type=new_file,
                   help="write the first episodes to this GIF file (its folder must exist)")
    p.add_argument("--gif-episodes", type=whole(1), default=3,
                   help="how many episodes the GIF shows (default: 3)")
    p.add_argument("--fps", type=whole(1), default=10,
                   help="GIF frames per second (default: 10)")
    return p.parse_args(argv)


SYSTEMS = {"dubins": (("v", "omega"), lambda: dubins_action),
           "lunar_lander": (("u1", "u2"), lambda: lander_action(paper_to_action))}
"""Each system a controller file may name: its controls, and the map of their values to the
environment's actions."""


def action_map(path: str, controller: Any):
    """Controller control values -> environment action, for the system the file names; refuse
    a file whose controls are not that system's."""
    system = controller.meta["system"]
    if system not in SYSTEMS:
        raise PersistError(f"{path!r} names an unknown system {system!r} (known: "
                           f"{', '.join(sorted(SYSTEMS))})")
    controls, make = SYSTEMS[system]
    if tuple(controller.controls) != controls:
        raise PersistError(f"{path!r} says it is a {system!r} controller, but its controls are "
                           f"{list(controller.controls)}, not {list(controls)}")
    return make()


def make_env(path: str, meta: dict):
    """The environment the controller file names (held for its period); refuse an id that is
    not registered."""
    env_id = meta["env_id"]
    if env_id not in gymnasium.registry:
        known = ", ".join(sorted(k for k in gymnasium.registry if k.startswith("redax/")))
        raise PersistError(f"{path!r} is for the environment {env_id!r}, which is not "
                           f"registered (known: {known})")
    env = gymnasium.make(env_id, **meta.get("env_kwargs", {}))
    period = int(meta.get("period", 1))
    return HoldAction(env, period) if period > 1 else env


def write_gif(path: str, meta: dict, policy: ControllerPolicy, starts: np.ndarray,
              max_steps: int, fps: int) -> int:
    """Render the episodes from `starts` frame by frame into one GIF; returns the frame count."""
    from PIL import Image

    env = gymnasium.make(meta["env_id"], render_mode="rgb_array", **meta.get("env_kwargs", {}))
    period = int(meta.get("period", 1))
    frames = []
    for start in starts:
        obs, _ = env.reset(options={"state": start})
        frames.append(env.render())
        for _ in range(max_steps):
            action = policy(obs)
            done = False
            for _ in range(period):
                obs, _, terminated, truncated, _ = env.step(action)
                done = terminated or truncated
                if done:
                    break
            frames.append(env.render())
            if done:
                break
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps),
                   loop=0)
    env.close()
    return len(images)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    controller = load_controller(args.controller)
    meta = controller.meta
    for key in ("system", "env_id"):
        if key not in meta:
            raise PersistError(f"{args.controller!r} does not say its {key}; save it with "
                               "scripts/dubins.py or scripts/lunar_lander.py")
    env = make_env(args.controller, meta)
    policy = ControllerPolicy(controller, action_map=action_map(args.controller, controller),
                              action_space=env.action_space)
    steps = int(meta.get("game_steps", 100)) + 1
    report = validate(env, policy, episodes=args.episodes, max_steps=steps, seed=args.seed,
                      winning=controller)
    print(report.summary())
    if args.gif:
        n = write_gif(args.gif, meta, policy, report.initial_states[: args.gif_episodes], steps,
                      args.fps)
        print(f"wrote {n} frames to {args.gif}")
    cl = closed_loop_summary(report)
    return 0 if cl["all_met_spec"] or meta.get("abstraction", {}).get("sound") is False else 1


if __name__ == "__main__":
    sys.exit(run_main(main))
