"""One evaluation episode and what it records: the core every evaluation (a CLI run, the returns
suite, a Ray actor) plays, and the summary row of an agent's episodes."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.baselines import Planner
from agents.common.tables import mean_std
from agents.env.rewards import RewardInput
from agents.evaluation.condition_metrics import condition_metrics

__all__ = ["EpisodeRecord", "evaluate", "run_episode", "stop_metrics", "summarise"]


@dataclass
class EpisodeRecord:
    """What one evaluation episode produced.

    Attributes:
        coverage_per_step: coverage after each step [%] (index 0: before any step).
        camera_object_m_per_scan: where each scan was taken from, the camera's position in the
            object frame [m] (``agents.evaluation.decision_spread`` reads how the views follow
            the part).
        coverage_per_scan: the true coverage after each scan [%].
        estimates: the coverage estimate after each scan (``agents.evaluation.stopping``), with
            the truth beside it; empty when no estimate ran.
        stop_reason: what ended the episode when not the simulator's goal test: "estimate",
            "scan_cap", "fixed", "change" (None: the oracle or the step limit).
        condition_tags, condition_states: the condition report at the episode's end (the tags
            said, component -> state; ``agents.inspection.condition``), None without one.
        true_tags: the part's manifest tags (None: not a motorgen part, or no report).
    """

    agent: str
    motor_id: str
    seed: int
    coverage: float = 0.0
    coverage_surface: float = 0.0
    reward: float = 0.0
    scans: int = 0
    steps: int = 0
    success: bool = False
    unreachable: int = 0
    decision_time_s: list[float] = field(default_factory=list)
    path_length_rad: float = 0.0
    path_duration_s: float = 0.0
    coverage_per_step: list[float] = field(default_factory=list)
    turntable_deg_per_step: list[float] = field(default_factory=list)
    unreachable_reasons: list[str] = field(default_factory=list)
    placement: dict[str, Any] = field(default_factory=dict)
    planner_info: dict[str, Any] = field(default_factory=dict)
    camera_object_m_per_scan: list[list[float]] = field(default_factory=list)
    coverage_per_scan: list[float] = field(default_factory=list)
    estimates: list[dict[str, Any]] = field(default_factory=list)
    stop_reason: str | None = None
    condition_tags: list[str] | None = None
    condition_states: dict[str, str] | None = None
    true_tags: list[str] | None = None


def run_episode(
    env: Any, planner: Planner, seed: int, motor_index: int, condition: Any | None = None
) -> EpisodeRecord:
    """Play one episode; the planner's own compute (begin_episode + act) is its decision time.

    The set-up time of ``begin_episode`` (set cover scores all its candidates there) is charged to
    the first decision. A planner's ``episode_info`` (the optimal planner's proof and solve time)
    is kept in ``planner_info``. With ``condition`` (an ``agents.inspection.ConditionEstimator``)
    the episode's cloud and scans get a condition report, kept beside the part's manifest tags.
    """
    obs, info = env.reset(seed=seed, options={"motor_index": motor_index})
    unwrapped = env.unwrapped
    record = EpisodeRecord(
        planner.name,
        info["motor_id"],
        seed,
        coverage_per_step=[0.0],
        turntable_deg_per_step=[info["turntable_deg"]],
        placement=info["placement"],
    )
    t0 = time.perf_counter()
    planner.begin_episode(unwrapped, seed)
    record.planner_info = dict(getattr(planner, "episode_info", {}))
    done = False
    while not done:
        action = planner.act(obs, info)
        if action is None:  # the planner has no further view: the episode ends here
            record.reward += unwrapped.reward_fn(
                RewardInput(
                    info["coverage"],
                    info["coverage"],
                    info["scans"],
                    True,
                    unwrapped.config.goal_pct,
                )
            )
            break
        record.decision_time_s.append(time.perf_counter() - t0)
        obs, reward, terminated, truncated, info = env.step(action)
        t0 = time.perf_counter()
        record.reward += reward
        record.coverage_per_step.append(info["coverage"])
        record.turntable_deg_per_step.append(info["turntable_deg"])
        if info["camera_object_m"] is not None:
            record.camera_object_m_per_scan.append(info["camera_object_m"])
        if info["scans"] > len(record.coverage_per_scan):
            record.coverage_per_scan.append(info["coverage"])
        if not info["reachable"]:
            record.unreachable_reasons.append(info["reason"])
        done = terminated or truncated
    finish = getattr(planner, "finish", None)
    if finish is not None:
        finish()
    record.estimates = list(getattr(planner, "estimates", []))
    record.stop_reason = getattr(planner, "stop_reason", None)
    record.coverage = info["coverage"]
    record.coverage_surface = info["coverage_surface"]
    record.scans, record.steps = info["scans"], info["steps"]
    record.unreachable = info["unreachable"]
    record.success = info["goal_reached"]
    record.path_length_rad, record.path_duration_s = (
        info["path_length_rad"],
        info["path_duration_s"],
    )
    if condition is not None:
        _report_condition(record, unwrapped, condition)
    return record


def _report_condition(record: EpisodeRecord, env: Any, condition: Any) -> None:
    from agents.env.motors import manifest_tags

    cloud = env.cloud()
    if len(cloud) >= 20:
        report = condition.report(cloud, env.T_object_scans)
        record.condition_tags, record.condition_states = report.tags, report.states()
    else:  # nothing scanned: every component unseen, nothing said
        record.condition_tags, record.condition_states = [], {}
    if env.motors.is_motorgen:
        record.true_tags = manifest_tags(env.motors.directory).get(record.motor_id, [])


def evaluate(
    agents: Sequence[str],
    env_kwargs: dict[str, Any],
    episodes: int,
    seed: int = 0,
    stop: str | None = None,
    condition_report: bool = False,
) -> list[EpisodeRecord]:
    """Run each agent for ``episodes`` episodes; episode i uses held-out motor i mod n_motors.
    With ``stop``, each episode ends by that rule (``agents.evaluation.stopping``); with
    ``condition_report``, each gets a condition report (``run_episode``)."""
    from agents.env import make_env
    from agents.evaluation.planners import make_planner, stop_env_kwargs

    condition = None
    if condition_report:
        from agents.inspection import ConditionEstimator

        condition = ConditionEstimator.default()
    records = []
    for name in agents:
        planner = make_planner(name, stop)
        # a policy fixes the observation and action it was trained with
        policy_kwargs = planner.env_kwargs() if hasattr(planner, "env_kwargs") else {}
        env = make_env(**{**env_kwargs, **policy_kwargs, **stop_env_kwargs(stop),
                          "plan_paths": True})  # fmt: skip
        n_motors = len(env.unwrapped.motors)
        for i in tqdm(range(episodes), desc=f"eval {planner.name}", unit="ep"):
            records.append(run_episode(env, planner, seed + i, i % n_motors, condition))
        env.close()
    return records


def stop_metrics(records: Sequence[EpisodeRecord], goal_pct: float = 90.0) -> dict[str, Any]:
    """How well episodes stopped and how good the estimate was: ``oracle_scans`` (mean first
    scan at the goal, over the episodes that reached it), ``premature_pct`` (stopped by a rule
    below the goal), ``cap_pct`` (stopped by the scan cap), ``estimate_error_pct`` (median
    |estimate - truth| over every scan) and ``interval_pct`` (scans whose interval holds the
    truth)."""
    first = [next((k + 1 for k, c in enumerate(r.coverage_per_scan) if c >= goal_pct), None)
             for r in records]  # fmt: skip
    reached = [f for f in first if f is not None]
    by_rule = [r.stop_reason in ("estimate", "fixed", "change") for r in records]
    premature = [b and r.coverage < goal_pct for b, r in zip(by_rule, records, strict=True)]
    estimates = [e for r in records for e in r.estimates]
    error = [abs(e["value_pct"] - e["truth_pct"]) for e in estimates]
    inside = [e["low_pct"] <= e["truth_pct"] <= e["high_pct"] for e in estimates]
    return {
        "oracle_scans": mean_std(reached) if reached else "-",
        "premature_pct": f"{100.0 * np.mean(premature):.1f}",
        "cap_pct": f"{100.0 * np.mean([r.stop_reason == 'scan_cap' for r in records]):.1f}",
        "estimate_error_pct": f"{np.median(error):.2f}" if error else "-",
        "interval_pct": f"{100.0 * np.mean(inside):.1f}" if inside else "-",
    }


def summarise(records: Sequence[EpisodeRecord], goal_pct: float = 90.0) -> list[dict[str, Any]]:
    """One row per agent: mean and std of each metric over its episodes (and, where the
    episodes carry estimates, ``stop_metrics``)."""
    rows = []
    for agent in dict.fromkeys(r.agent for r in records):
        rs = [r for r in records if r.agent == agent]
        decision_ms = [1e3 * float(np.mean(r.decision_time_s or [0.0])) for r in rs]
        rows.append(
            {
                "agent": agent,
                "episodes": len(rs),
                "coverage_pct": mean_std([r.coverage for r in rs]),
                "surface_pct": mean_std([r.coverage_surface for r in rs]),
                "reward": mean_std([r.reward for r in rs]),
                "scans": mean_std([r.scans for r in rs]),
                "success_pct": f"{100.0 * np.mean([r.success for r in rs]):.1f}",
                "unreachable_per_ep": mean_std([r.unreachable for r in rs]),
                "decision_ms": mean_std(decision_ms),
                "path_length_rad": mean_std([r.path_length_rad for r in rs]),
                "path_duration_s": mean_std([r.path_duration_s for r in rs]),
                **(stop_metrics(rs, goal_pct) if any(r.estimates for r in rs) else {}),
                **(
                    {"condition": condition_metrics(rs)}
                    if any(r.condition_tags is not None for r in rs)
                    else {}
                ),
            }
        )
    return rows
