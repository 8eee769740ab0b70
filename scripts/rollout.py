"""Load a saved controller and roll it out in the environment it was synthesized for.

The controller file (written by scripts/dubins.py or scripts/lunar_lander.py) records its
environment, the environment's options, the controller period and its fallback controls; this
program rebuilds the policy, runs --episodes closed-loop episodes from random winning states (or,
with --from-reset, from the environment's own reset(seed=i) distribution, the policy falling
back outside its winning set), prints the report (and the from_reset block as JSON), and with
--gif writes the first --gif-episodes episodes as an animated GIF captioned with the episode,
the step and how the episode ended.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

import gymnasium

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import (  # noqa: E402
    closed_loop_summary,
    from_reset_summary,
    reached_by,
    run_main,
)
from flags import new_file, whole  # noqa: E402

import envs  # noqa: E402,F401  (registers the environments)
from controllers import (  # noqa: E402
    ControllerPolicy,
    HoldAction,
    validate,
    validate_from_reset,
)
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
    p.add_argument("--from-reset", action="store_true",
                   help="start from env.reset(seed=seed + i) instead of winning states")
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


def write_gif(path: str, meta: dict, policy: ControllerPolicy, starts: list[dict],
              max_steps: int, fps: int) -> int:
    """Render episodes frame by frame into one GIF, each frame captioned with the episode, the
    controller step and, at its end, the termination reason. `starts`: `reset` keyword
    arguments per episode. Returns the frame count."""
    from PIL import Image, ImageDraw

    env = gymnasium.make(meta["env_id"], render_mode="rgb_array", **meta.get("env_kwargs", {}))
    period = int(meta.get("period", 1))
    images = []

    def frame(episode: int, step: int, reason: str | None) -> None:
        image = Image.fromarray(env.render())
        caption = f"episode {episode}  step {step}" + (f"  {reason}" if reason else "")
        ImageDraw.Draw(image).text((8, 8), caption, fill=(255, 255, 255))
        images.append(image)

    for episode, kwargs in enumerate(starts):
        obs, _ = env.reset(**kwargs)
        frame(episode, 0, None)
        for step in range(1, max_steps + 1):
            action = policy(obs)
            for _ in range(period):
                obs, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            end = terminated or truncated
            reason = (info.get("reason") or ("truncated" if truncated else None)) if end else None
            frame(episode, step, reason)
            if end:
                images.extend([images[-1]] * fps)  # hold the last frame for a second
                break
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
    to_action = action_map(args.controller, controller)
    idle = meta.get("idle") or None
    policy = ControllerPolicy(controller, action_map=to_action, action_space=env.action_space,
                              on_outside="fallback" if idle else "raise",
                              fallback_action=to_action(idle) if idle else None)
    steps = int(meta.get("game_steps", 100)) + 1
    if args.from_reset:
        report = validate_from_reset(env, policy, episodes=args.episodes, seed=args.seed)
        starts = [{"seed": args.seed + k} for k in range(args.gif_episodes)]
        steps = 1000
        print(json.dumps({"from_reset": from_reset_summary(report)}, indent=1))
    else:
        report = validate(env, policy, episodes=args.episodes, seed=args.seed,
                          winning=controller, max_steps=None if idle else steps,
                          reached=reached_by(meta.get("reached_info")))
        starts = [{"options": {"state": s}} for s in report.initial_states[: args.gif_episodes]]
    print(report.summary())
    if args.gif:
        n = write_gif(args.gif, meta, policy, starts, steps, args.fps)
        print(f"wrote {n} frames to {args.gif}")
    cl = closed_loop_summary(report)
    return 0 if cl["all_met_spec"] or meta.get("abstraction", {}).get("sound") is False else 1


if __name__ == "__main__":
    sys.exit(run_main(main))
