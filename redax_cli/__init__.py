"""The command-line programs of redax: the `redax` command and the repository's `scripts/`.

Each program is a module with `parse(argv)` and `main(argv) -> exit code`: `dubins`, `lander`,
`rollout`, `patrol`, `sequence`; `redax_cli.main` dispatches `redax COMMAND`. The pieces they
share: `flags` (argument types), `options` (the flags every synthesis takes), `outdir` (one
run owns its output folder), `run` (synthesize-then-rollout, stage by stage), `summary`
(summary.json), `exits` (exit codes), and `gym_task`, the template of a Gymnasium task
(`GymTask`, `task_parser`, `task_main`, `run_task`; see docs/gymnasium.md).

Imports envs, controllers and redax; nothing imports it.
"""

from controllers.closed_loop import action_table, make_env, policy_for, table_maps
from redax_cli.gym_task import GymTask, run_task, task_main, task_parser
from redax_cli.main import COMMANDS, main
from redax_cli.run import Run, synthesize_then_rollout

__all__ = ["COMMANDS", "GymTask", "Run", "action_table", "main", "make_env", "policy_for",
           "run_task", "synthesize_then_rollout", "table_maps", "task_main", "task_parser"]
