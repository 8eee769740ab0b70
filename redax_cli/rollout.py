"""Load a saved controller and roll it out in the environment it was synthesized for.

Any controller file whose metadata names a registered environment (`env_id`, with its options
`env_kwargs` and the controller `period`) and an action table (`actions`, see
`redax_cli.closed_loop`) replays, as `redax dubins` and `redax lander` write them; its idle
controls, where it names them, are the fallback outside the winning set. This program
rebuilds the policy, runs --episodes closed-loop episodes from random winning states (or,
with --from-reset, from the environment's own reset(seed=i) distribution, the policy falling
back outside its winning set), prints the report (and the from_reset block as JSON), and with
--gif writes the first --gif-episodes episodes as an animated GIF captioned with the episode,
the step and how the episode ended.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from typing import Any, TypedDict, cast

import numpy as np

from controllers import CascadePolicy, ControllerPolicy, validate, validate_from_reset
from controllers.closed_loop import idle_controls, make_env, policy_for, reached_by, table_maps
from controllers.gym_tasks import StatesInTurn
from controllers.load import load_policy
from redax.errors import PersistError
from redax.files.persist import read_document
from redax.pipeline.cascade_file import KIND as CASCADE
from redax.synthesis.controller_files import load_controller
from redax_cli.flags import new_file, whole
from redax_cli.jsondata import block, number
from redax_cli.summary import closed_loop_summary, from_reset_summary


class ResetArgs(TypedDict, total=False):
    """The keyword arguments of one episode's `env.reset`."""

    seed: int
    options: dict[str, object]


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


def write_gif(path: str, meta: Mapping[str, object], policy: ControllerPolicy | CascadePolicy,
              starts: list[ResetArgs], max_steps: int, fps: int) -> int:
    """Render episodes frame by frame into one GIF, each frame captioned with the episode, the
    controller step and, at its end, the termination reason. `starts`: `reset` keyword
    arguments per episode; `meta`: the environment (`env_id`, `env_kwargs`, `period`).
    Returns the frame count."""
    from PIL import Image, ImageDraw

    env_kwargs = meta.get("env_kwargs", {})
    if not isinstance(env_kwargs, Mapping):
        raise PersistError(f"the environment's options {env_kwargs!r} are no {{name: value}}")
    env = make_env(str(meta["env_id"]), env_kwargs, render_mode="rgb_array")
    period = int(number(meta.get("period", 1)))
    images: list[Image.Image] = []

    def frame(episode: int, step: int, reason: str | None) -> None:
        image = Image.fromarray(cast(np.ndarray, env.render()))  # render_mode="rgb_array"
        caption = f"episode {episode}  step {step}" + (f"  {reason}" if reason else "")
        ImageDraw.Draw(image).text((8, 8), caption, fill=(255, 255, 255))
        images.append(image)

    for episode, kwargs in enumerate(starts):
        obs, _ = env.reset(**kwargs)
        if hasattr(policy, "reset"):
            policy.reset()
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
    if read_document(args.controller).get("kind") == CASCADE:
        return _cascade(args)
    controller = load_controller(args.controller)
    meta = controller.meta
    for key in ("env_id", "actions"):
        if not meta.get(key):
            raise PersistError(f"{args.controller!r} does not say its {key}: a replayable "
                               "controller file names its registered environment (env_id) and "
                               "its action table (actions), as `redax dubins` and `redax "
                               "lander` write them")
    try:
        env = make_env(str(meta["env_id"]), block(meta.get("env_kwargs", {})),
                       int(number(meta.get("period", 1))))
    except PersistError as exc:
        raise PersistError(f"{args.controller!r}: {exc}") from None
    action_of, cost = table_maps(args.controller, controller, meta["actions"])
    idle = idle_controls(args.controller, meta.get("idle"))
    policy = policy_for(controller, env, action_of, idle, cost)
    steps = int(number(meta.get("game_steps", 100))) + 1
    reached = meta.get("reached_info")
    starts: list[ResetArgs]
    if args.from_reset:
        report = validate_from_reset(env, policy, episodes=args.episodes, seed=args.seed)
        starts = [{"seed": args.seed + k} for k in range(args.gif_episodes)]
        steps = 1000
        print(json.dumps({"from_reset": from_reset_summary(report)}, indent=1))
    else:
        report = validate(env, policy, episodes=args.episodes, seed=args.seed,
                          winning=controller, max_steps=None if idle else steps,
                          reached=reached_by(reached if isinstance(reached, str) else None))
        starts = [{"options": {"state": s}} for s in report.initial_states[: args.gif_episodes]]
    print(report.summary())
    if args.gif:
        n = write_gif(args.gif, meta, policy, starts, steps, args.fps)
        print(f"wrote {n} frames to {args.gif}")
    cl = closed_loop_summary(report)
    sound = block(meta.get("abstraction", {})).get("sound")
    return 0 if cl["all_met_spec"] or sound is False else 1



def _cascade(args: argparse.Namespace) -> int:
    """Replay a saved cascade frame by frame (`controllers.load_policy`)."""
    policy = load_policy(args.controller)
    if not isinstance(policy, CascadePolicy):  # a cascade file loads as one
        raise PersistError(f"{args.controller!r} holds no cascade")
    meta = policy.meta
    env_id = str(meta["env_id"])
    env_kwargs = dict(block(meta.get("env_kwargs", {})))
    starts: list[ResetArgs]
    if args.from_reset:
        env = make_env(env_id, env_kwargs)
        starts = [{"seed": args.seed + k} for k in range(args.gif_episodes)]
    else:
        lander: Any = make_env(env_id, env_kwargs).unwrapped  # the environment's own `region`
        states = policy.winning_starts(args.episodes, args.seed, within=lander.region)
        if not len(states):
            raise PersistError(f"{args.controller!r}: no start wins at the initial reference")
        env = make_env(env_id, {**env_kwargs, "initial_state": StatesInTurn(states)})
        starts = [{"seed": args.seed + k} for k in range(min(args.gif_episodes, len(states)))]
    report = validate_from_reset(env, policy, episodes=args.episodes, seed=args.seed)
    print(json.dumps({"from_reset" if args.from_reset else "from_winning":
                      from_reset_summary(report)}, indent=1))
    print(report.summary())
    if args.gif:
        gif_kwargs = env_kwargs if args.from_reset else {**env_kwargs,
                                                         "initial_state": StatesInTurn(states)}
        n = write_gif(args.gif, {**meta, "env_kwargs": gif_kwargs}, policy, starts, 1000,
                      args.fps)
        print(f"wrote {n} frames to {args.gif}")
    won = np.asarray(report.started_winning, dtype=bool)
    failed = {f.episode for f in report.failures}
    return 0 if all(i not in failed for i in np.flatnonzero(won)) else 1
