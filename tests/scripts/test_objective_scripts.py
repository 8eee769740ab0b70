"""End-to-end runs of scripts/dubins_patrol.py and scripts/dubins_sequence.py (7 bits, fewer
episodes than their defaults), judged by their summaries, figures and saved controllers."""

from __future__ import annotations

import json

from redax import load_automaton_controller
from tests.scripts.test_dubins_script import run


def test_patrol_laps_around_the_obstacle_without_touching_it(tmp_path) -> None:
    proc = run("dubins_patrol.py", "--out", str(tmp_path), "--episodes", "20", "--max-steps",
               "300", "--laps", "10", "--no-progress")
    summary = json.loads((tmp_path / "summary.json").read_text())
    cl = summary["closed_loop"]
    assert cl["episodes"] == 20 and cl["min_laps"] >= 10 and cl["obstacle_hits"] == 0
    assert cl["automaton_min_laps"] >= cl["min_laps"]
    assert summary["objective"] == "buchi" and summary["fixed_point"] and summary["sound"]
    assert 0 < summary["winning_states"] < summary["states_total"]
    assert "min laps" in proc.stdout
    for name in ("patrol.png", "trace.png"):
        assert (tmp_path / name).stat().st_size > 1000
    ctrl = load_automaton_controller(tmp_path / "controller.redax")
    assert ctrl.kind == "buchi" and ctrl.winning_set.count() == summary["winning_states"]


def test_sequence_visits_three_regions_in_order(tmp_path) -> None:
    run("dubins_sequence.py", "--out", str(tmp_path), "--episodes", "20", "--no-progress")
    summary = json.loads((tmp_path / "summary.json").read_text())
    cl = summary["closed_loop"]
    assert cl["episodes"] == cl["completed"] == cl["in_order"] == 20
    assert cl["obstacle_hits"] == 0 and cl["max_steps"] <= summary["game_steps"]
    assert summary["objective"] == "reach" and summary["fixed_point"]
    assert (tmp_path / "sequence.png").stat().st_size > 1000


def test_patrol_explains_its_flags() -> None:
    proc = run("dubins_patrol.py", "--help")
    assert "--laps" in proc.stdout and "Büchi" in proc.stdout
