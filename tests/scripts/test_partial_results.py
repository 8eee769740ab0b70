"""A game that reached its fixed point but whose controller hit the BDD memory cap stops the
program like any capped run: exit code 4, the reason and the resume command on stderr, no
traceback and no controller file claimed."""

from __future__ import annotations

import argparse

import pytest

from redax.files.checkpoint import Checkpoint
from redax.models.dubins import dubins_problem
from redax.synthesis.games import GameResult, IterationRecord
from redax_cli.exits import EXIT_MEMORY
from redax_cli.outdir import OutputFolder
from redax_cli.run import CheckpointPlan, stop_if_partial


def test_a_controller_past_the_memory_cap_stops_with_exit_4(tmp_path, capsys) -> None:
    game_file = tmp_path / "game.redax"
    game_file.write_bytes(b"saved game")
    plan = CheckpointPlan(asked=None, game_file=str(game_file), samples_file=None,
                          samples=None, game=Checkpoint(str(game_file)))
    trace = [IterationRecord(1, 10, 3, 0.1), IterationRecord(2, 25, 7, 0.2)]
    result = GameResult(dubins_problem(5).target(), 2, True, None, trace,
                        reason="no controller: BDD memory cap hit")
    with OutputFolder(str(tmp_path / "out")) as folder, pytest.raises(SystemExit) as stopped:
        stop_if_partial(result, argparse.Namespace(max_memory=1_000), folder, plan, {})
    assert stopped.value.code == EXIT_MEMORY
    err = capsys.readouterr().err
    assert "--max-memory 1000 bytes was exceeded: no controller: BDD memory cap hit after 2 " \
           "complete iterations (25 winning states)" in err
    assert f"Continue with --resume {game_file}" in err and "controller.redax" not in err
    assert not (tmp_path / "out" / "controller.redax").exists()


def test_a_finished_game_with_its_controller_goes_on(tmp_path) -> None:
    plan = CheckpointPlan(None, str(tmp_path / "game.redax"), None, None, None)
    problem = dubins_problem(5)
    result = GameResult(problem.target(), 1, True, object(), [IterationRecord(1, 10, 3, 0.1)])
    with OutputFolder(str(tmp_path / "out")) as folder:
        assert stop_if_partial(result, argparse.Namespace(max_memory=None), folder, plan,
                               {}) is None
