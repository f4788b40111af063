"""The returns benchmark: planners on held-out parts under named conditions of part and clamping.

``vpp-eval --suite returns`` runs every planner on every condition of
``agents.env.conditions.CONDITIONS`` and writes ``suite.json``, ``suite.md`` and
``suite_scans.png`` (scans per condition and planner). Each condition is one row of a table; its
parts are generated on demand into the cache (``agents.env.conditions.condition_motors``), so a
run needs no data set; the suite plays their held-out split (by seed), which no shipped planner
was trained or built on.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.baselines import FixedPlan, FixedPlanner, OptimalPlanner, Planner
from agents.common.process_pool import torch_safe_pool
from agents.common.tables import markdown_table, mean_std
from agents.env.conditions import (
    CONDITIONS,
    Condition,
    condition_motors,
)
from agents.evaluation.condition_metrics import condition_metrics, condition_table
from agents.evaluation.cycle_time import CycleTimeModel
from agents.evaluation.decision_spread import plot_decision_spread, spread_markdown, spread_table
from agents.evaluation.episode import EpisodeRecord, run_episode, stop_metrics
from agents.evaluation.planners import (
    agent_names,
    default_estimator,
    fixed_plan,
    make_planner,
    stop_env_kwargs,
)
from agents.evaluation.plots import plot_calibration, plot_suite
from agents.evaluation.stopping import StoppingPlanner, parse_stop
from agents.planning.registry import DEFAULT_POLICY, planner_files, resolve_planner_file
from motorgen.export import atomic_write

__all__ = [
    "BASELINES",
    "SuiteError",
    "SuiteResult",
    "default_agents",
    "fixed_plan",
    "run_suite",
    "suite_rows",
    "write_suite",
]

BASELINES = ("random", "heuristic", "fixed", "setcover", "optimal")


class SuiteError(ValueError):
    """A suite run asked for something that does not exist (condition, agent, count)."""


def default_agents() -> list[str]:
    """What a suite runs when no agent is named: every baseline, the default planner and every
    other planner file of the policy folder."""
    files = [str(p) for p in planner_files() if p.stem != DEFAULT_POLICY]
    return [*BASELINES, DEFAULT_POLICY, *files]


@dataclass
class SuiteResult:
    """What a suite run produced: episodes per condition (and the fixed plan, if one ran)."""

    records: dict[str, list[EpisodeRecord]] = field(default_factory=dict)
    fixed_plan: FixedPlan | None = None


@dataclass(frozen=True)
class _Job:
    """One condition's run, as a worker process receives it (everything picklable)."""

    condition: str
    agents: tuple[str, ...]
    plan: FixedPlan | None
    parts: int
    seed: int
    time_limit_s: float
    root: Path | None
    env_kwargs: dict[str, Any]
    stops: tuple[str, ...] = ()
    condition_report: bool = False


def _make_planner(name: str, job: _Job) -> Planner:
    """The job's own fixed plan and optimal time limit; any other agent as ``vpp-eval`` makes it."""
    if name == "fixed" and job.plan is not None:
        return FixedPlanner(job.plan)
    if name == "optimal":
        return OptimalPlanner(time_limit_s=job.time_limit_s)
    return make_planner(name)


def _run_condition(job: _Job) -> list[EpisodeRecord]:
    """Every planner on the condition's held-out parts."""
    from agents.env import make_env

    condition = CONDITIONS[job.condition]
    motors = condition_motors(condition.parts, job.parts, "heldout", job.root)
    base = {**job.env_kwargs, "motors": str(motors), "split": "heldout",
            "placement": condition.placement, "plan_paths": True}  # fmt: skip
    envs: dict[tuple, Any] = {}  # planners with the same action type share one environment
    condition = None
    if job.condition_report:  # made in this process: a worker of the pool has its own
        from agents.inspection import ConditionEstimator

        condition = ConditionEstimator.default()
    records = []
    runs = [(name, stop) for name in job.agents for stop in (job.stops or (None,))]
    for name, stop in runs:
        planner = _make_planner(name, job)
        if stop is not None:
            planner = StoppingPlanner(planner, stop, default_estimator())
        kwargs = {**base, **(planner.env_kwargs() if hasattr(planner, "env_kwargs") else {}),
                  **stop_env_kwargs(stop)}  # fmt: skip
        key = tuple(sorted((k, repr(v)) for k, v in kwargs.items()))
        env = envs.get(key) or envs.setdefault(key, make_env(**kwargs))
        n = len(env.unwrapped.motors)
        for i in tqdm(range(job.parts), desc=f"{job.condition} {planner.name}", unit="part"):
            records.append(run_episode(env, planner, job.seed + i, i % n, condition))
    for env in envs.values():
        env.close()
    return records


def run_suite(
    agents: Sequence[str],
    conditions: Sequence[str],
    parts: int,
    seed: int = 0,
    time_limit_s: float = 20.0,
    train_episodes: int = 8,
    root: Path | None = None,
    env_kwargs: dict[str, Any] | None = None,
    jobs: int = 1,
    stops: Sequence[str] = (),
    condition_report: bool = False,
) -> SuiteResult:
    """Run ``agents`` on ``parts`` held-out parts of each condition (every move planned).

    Episode i of a condition is held-out part i with reset seed ``seed + i``: every planner sees
    the same parts in the same clamping. The results do not depend on ``jobs``.

    Args:
        agents: baseline names (``BASELINES``), "shape_prior", policy ``.zip`` and shape prior
            ``.npz`` paths.
        conditions: names of ``CONDITIONS``.
        parts: held-out parts per condition.
        seed: reset seed of the first episode.
        time_limit_s: the optimal planner's time limit per part [s].
        train_episodes: training episodes (part x placement) the fixed sequence is planned on.
        root: cache folder of the parts and the fixed plan (default under ``$MOTORVPP_CACHE``).
        env_kwargs: further environment arguments (goal, samples, ...).
        jobs: conditions run at once, each in its own process.
        stops: how episodes end (``agents.evaluation.stopping.parse_stop``), each agent once per
            stop; none: the oracle, with no estimate recorded.
        condition_report: a condition report at each episode's end (``run_episode``).
    """
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise SuiteError(f"unknown condition(s) {unknown}: use {list(CONDITIONS)}")
    bad = [a for a in agents if a not in agent_names() and resolve_planner_file(a) is None]
    if bad:
        raise SuiteError(f"agent(s) {bad}: not one of {agent_names()}, an existing policy .zip "
                         "nor shape prior .npz")  # fmt: skip
    if parts < 1 or jobs < 1:
        raise SuiteError(f"parts per condition ({parts}) and jobs ({jobs}) must be >= 1")
    result = SuiteResult()
    # the parts first, here: conditions that share generation options (nominal, turned, flipped,
    # standing) share one dataset, and two processes may not write one dataset at once
    for name in conditions:
        condition_motors(CONDITIONS[name].parts, parts, "heldout", root)
    if "fixed" in agents:  # planned before any condition runs: once, whatever the conditions
        result.fixed_plan = fixed_plan(train_episodes, root)
    for stop in stops:
        try:
            parse_stop(stop)
        except ValueError as exc:
            raise SuiteError(str(exc)) from None
    todo = [_Job(name, tuple(agents), result.fixed_plan, parts, seed, time_limit_s, root,
                 dict(env_kwargs or {}), tuple(stops), condition_report)
            for name in conditions]  # fmt: skip
    if jobs == 1 or len(todo) == 1:
        outcomes = [_run_condition(job) for job in todo]
    else:
        with torch_safe_pool(jobs) as pool:  # a policy may have been loaded here to check it
            outcomes = list(pool.map(_run_condition, todo))
    for job, outcome in zip(todo, outcomes, strict=True):
        result.records[job.condition] = outcome
    return result


def _notes(records: Sequence[EpisodeRecord]) -> str:
    infos = [r.planner_info for r in records if "proven" in r.planner_info]
    if not infos:
        return ""
    proven = sum(bool(i["proven"]) for i in infos)
    solve = np.mean([i["solve_time_s"] for i in infos])
    return f"proven {proven}/{len(infos)}, solve {solve:.1f} s"


def suite_rows(result: SuiteResult, cycle: CycleTimeModel) -> list[dict[str, Any]]:
    """One row per condition x planner, then one summary row per planner over all conditions."""
    rows = []

    def row(condition: str, agent: str, rs: list[EpisodeRecord]) -> dict[str, Any]:
        cycles = [cycle.cycle_time_s(r.path_duration_s, r.turntable_deg_per_step, r.scans)
                  for r in rs]  # fmt: skip
        return {
            "condition": condition,
            "agent": agent,
            "parts": len(rs),
            "scans": mean_std([r.scans for r in rs]),
            "success_pct": f"{100.0 * np.mean([r.success for r in rs]):.0f}",
            "coverage_pct": mean_std([r.coverage for r in rs], 1),
            "path_rad": mean_std([r.path_length_rad for r in rs], 1),
            "cycle_s": mean_std(cycles, 1),
            **(stop_metrics(rs) if any(r.estimates for r in rs) else {}),
            **(
                {"condition_report": condition_metrics(rs)}
                if any(r.condition_tags is not None for r in rs)
                else {}
            ),
            "notes": _notes(rs),
        }

    everything: dict[str, list[EpisodeRecord]] = {}
    for condition, records in result.records.items():
        for agent in dict.fromkeys(r.agent for r in records):
            rs = [r for r in records if r.agent == agent]
            everything.setdefault(agent, []).extend(rs)
            rows.append(row(condition, agent, rs))
    for agent, rs in everything.items():
        rows.append(row("**all**", agent, rs))
    return rows


def _condition_record(condition: Condition) -> dict[str, Any]:
    parts = condition.parts
    return {"condition": parts.condition, "family": parts.family, "scale": parts.scale,
            "placement": repr(condition.placement)}  # fmt: skip


def write_suite(result: SuiteResult, out: Path, command: str, cycle: CycleTimeModel) -> str:
    """Write suite.json / suite.md / suite_scans.png into ``out`` (and, with the ``turned``
    condition, decision_spread.png and its table: do the views follow the part?); returns the
    Markdown tables."""
    rows = suite_rows(result, cycle)
    plain = [{k: v for k, v in r.items() if k != "condition_report"} for r in rows]
    table = markdown_table(plain) if rows else "(no condition ran)\n"
    if any("condition_report" in r for r in rows):
        table += (
            "\n"
            + condition_table(
                [
                    {
                        **r,
                        "agent": f"{r['agent']} ({r['condition']})",
                        "condition": r["condition_report"],
                    }
                    for r in rows
                    if "condition_report" in r
                ]
            )
            + "\n"
        )
    report = {
        "command": command,
        "cycle_time_model": asdict(cycle),
        "fixed_plan": None if result.fixed_plan is None else asdict(result.fixed_plan),
        "conditions": {c: _condition_record(CONDITIONS[c]) for c in result.records},
        "summary": rows,
        "episodes": {c: [asdict(r) for r in rs] for c, rs in result.records.items()},
    }
    atomic_write(out / "suite.json", json.dumps(report, indent=1, default=str).encode())
    spread = ""
    turned = result.records.get("turned")
    if turned:
        plot_decision_spread(turned, out / "decision_spread.png")
        spread = "\n" + spread_markdown(spread_table(turned))
    atomic_write(out / "suite.md", f"`{command}`\n\n{table}{spread}".encode())
    if result.records:
        plot_suite(result.records, out / "suite_scans.png")
        everything = [r for rs in result.records.values() for r in rs]
        if any(r.estimates for r in everything):
            plot_calibration(everything, out / "suite_calibration.png")
    return table + spread
