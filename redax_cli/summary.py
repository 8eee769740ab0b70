"""What every `summary.json` holds, how it is written, and its one-screen text form."""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np

from controllers.validate import ValidationReport
from redax.core.types import JSON, JSONObject
from redax_cli.jsondata import plain, section
from redax_cli.outdir import OutputFolder
from redax_cli.run import Run


def summary_of(run: Run, **extra: JSON) -> JSONObject:
    """The keys every `summary.json` has, plus `extra`."""
    problem, result, comps = run.problem, run.result, run.components
    target_states = problem.target().count()
    meta = next(iter(comps.values())).meta
    return {
        "system": problem.name,
        "states_total": problem.states_total,
        "target_states": target_states,
        "winning_states": result.trace[-1].states if result.trace else target_states,
        "game_steps": result.steps,
        "fixed_point": result.fixed_point,
        "abstraction_seconds": run.watch.seconds["abstraction"],
        "synthesis_seconds": run.watch.seconds["synthesis"],
        "rollout_seconds": run.watch.seconds["rollout"],
        "bdd_nodes": result.winning.nodes,
        "dynamics_nodes": int(sum(c.nodes for c in comps.values())),
        "sound": bool(meta.get("sound", False)),
        "period": problem.period,
        "engine": problem.mgr.backend,
        "variable_order": problem.mgr.order_record(),
        "closed_loop": closed_loop_summary(run.report),
        "from_reset": from_reset_summary(run.from_reset),
        "trace": [{"step": r.step, "states": r.states, "nodes": r.nodes, "seconds": r.seconds,
                   "coarsened": r.coarsened} for r in result.trace],
        **extra,
    }


def write_summary(folder: OutputFolder, summary: Mapping[str, object]) -> str:
    """Write `summary.json` into `folder` (numpy values become plain JSON); returns where it
    lies once published."""
    with open(folder.path("summary.json"), "w") as fh:
        json.dump(plain(summary), fh, indent=2, sort_keys=True)
    return folder.final("summary.json")


def print_summary(summary: Mapping[str, object], files: list[str]) -> None:
    """The one-screen text summary."""
    cl, abstraction = section(summary["closed_loop"]), section(summary["abstraction"])
    lines = [
        f"system               {summary['system']}",
        f"abstraction          {abstraction['sampler']} / "
        f"{abstraction['overapprox']} ({'sound' if summary['sound'] else 'EMPIRICAL'})",
        f"states in grid       {summary['states_total']:,}",
        f"target states        {summary['target_states']:,}",
        f"winning states       {summary['winning_states']:,}",
        f"game steps           {summary['game_steps']} "
        f"({'fixed point' if summary['fixed_point'] else 'step cap / interrupted'})",
        f"BDD nodes            {summary['bdd_nodes']:,} (winning set), "
        f"{summary['dynamics_nodes']:,} (dynamics)",
        f"abstraction          {summary['abstraction_seconds']:.2f} s",
        f"synthesis            {summary['synthesis_seconds']:.2f} s",
        f"closed loop          {cl['successes']}/{cl['episodes']} reached the target "
        f"(success rate {cl['success_rate']:.3f}, mean {cl['mean_steps'] or 0:.1f} steps)",
    ]
    if cl.get("failure_reasons"):
        lines.append(f"failures             {cl['failure_reasons']}")
    fr = summary.get("from_reset")
    if fr:
        fr = section(fr)
        lines.append(f"from env.reset()     {fr['successes']}/{fr['episodes']} succeeded "
                     f"(success rate {fr['success_rate']:.3f}), {fr['winning_starts']} started "
                     f"in the winning set; {fr['reasons']}")
    lines.append("files                " + ", ".join(files))
    print("\n".join(lines))


def closed_loop_summary(report: ValidationReport) -> JSONObject:
    """The closed-loop part of `summary.json` from a `ValidationReport`."""
    reasons: dict[str, int] = {}
    for f in report.failures:
        reasons[f.reason] = reasons.get(f.reason, 0) + 1
    mean = report.mean_steps_to_target
    return {
        "episodes": report.episodes,
        "successes": report.successes,
        "success_rate": report.success_rate,
        "mean_steps": None if np.isnan(mean) else mean,
        "max_steps": max(report.steps_to_target) if report.steps_to_target else None,
        "all_met_spec": report.all_met_spec,
        "failure_reasons": dict(reasons),
    }


def from_reset_summary(report: ValidationReport | None) -> JSONObject | None:
    """The `from_reset` part of `summary.json`: runs from the environment's own reset
    distribution, how many started in the winning set, and every termination reason."""
    if report is None:
        return None
    reasons: dict[str, int] = {}
    for r in report.reasons:
        reasons[str(r)] = reasons.get(str(r), 0) + 1
    winning = np.asarray(report.started_winning, dtype=bool)
    failed = {f.episode for f in report.failures}
    ok = np.array([k not in failed for k in range(report.episodes)])
    return {
        "episodes": report.episodes,
        "winning_starts": int(winning.sum()),
        "successes": report.successes,
        "success_rate": report.success_rate,
        "success_rate_from_winning_starts": float(ok[winning].mean()) if winning.any() else None,
        "mean_steps": float(np.mean(report.steps)),
        "reasons": dict(reasons),
    }

