"""Evaluate view planners on held-out motors: the results table of the project, and its plot.

``vpp-eval --agent heuristic --agent setcover --motors out/ --split heldout --episodes 20``
prints a Markdown table and writes ``<out>/eval.json``, ``<out>/eval.md`` and
``<out>/coverage_vs_scans.png`` and ``<out>/scans_needed.png`` (``agents.eval_plots``).
``--motors`` is a motorgen directory or a folder of a user's own STL/PLY/OBJ parts (``--units``,
ids from file names). Evaluation always plans joint paths (OMPL), whatever training did.
With ``--ray`` (or ``RAY_ADDRESS`` set) the episodes are played by actors on a Ray cluster
(``agents.ray_eval``): the same table, decision times aside.

``vpp-eval --suite returns --episodes 5`` runs the returns benchmark instead (``agents.suite``):
every baseline and shipped policy (or the ``--agent``s named) on 5 held-out parts of each
condition (``--conditions``), with a cycle-time column (``assets/cycle``).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.baselines import (
    HeuristicPlanner,
    OptimalPlanner,
    Planner,
    RandomPlanner,
    SetCoverPlanner,
)
from agents.cli_checks import (
    HelpFormatter,
    add_version,
    check_output_dir,
    check_policy_zip,
    command_args,
)
from agents.env.part_args import add_part_arguments, check_parts
from agents.env.rewards import RewardInput
from agents.eval_plots import plot_scans_needed
from motorgen.export import atomic_write, figure_png
from motorgen.ray_cluster import RayUnavailableError, ray_requested

__all__ = ["EpisodeRecord", "evaluate", "main", "make_planner", "summarise"]

PLANNERS: dict[str, Callable[[], Planner]] = {
    "random": RandomPlanner,
    "heuristic": HeuristicPlanner,
    "setcover": SetCoverPlanner,
    "optimal": OptimalPlanner,
}
# planned once on training parts (agents.suite.fixed_plan), not built from nothing
TRAINED_BASELINES = ("fixed",)


@dataclass
class EpisodeRecord:
    """What one evaluation episode produced.

    Attributes:
        coverage_per_step: coverage after each step [%] (index 0: before any step).
        camera_object_m_per_scan: where each scan was taken from, the camera's position in the
            object frame [m] (``agents.decision_spread`` reads how the views follow the part).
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


def make_planner(name: str) -> Planner:
    """A planner by name: a baseline, a trained policy's ``.zip``, a scorer's ``.pt`` or a shape
    prior's ``.npz``."""
    if name in PLANNERS:
        return PLANNERS[name]()
    if name == "fixed":
        from agents.baselines import FixedPlanner
        from agents.suite import fixed_plan

        return FixedPlanner(fixed_plan(train_episodes=8, root=None))
    if name.lower().endswith(".zip"):
        from agents.policies import PolicyPlanner

        return PolicyPlanner.load(name)
    if name.lower().endswith(".pt"):
        from agents.policies.scorer import ScorerPlanner

        return ScorerPlanner.load(name)
    if name.lower().endswith(".npz"):
        from agents.policies.shape_prior import ShapePriorPlanner

        return ShapePriorPlanner.load(name)
    raise ValueError(
        f"unknown agent {name!r}: use one of {sorted(PLANNERS)}, a policy .zip, a scorer .pt or "
        "a shape prior .npz"
    )


def run_episode(env: Any, planner: Planner, seed: int, motor_index: int) -> EpisodeRecord:
    """Play one episode; the planner's own compute (begin_episode + act) is its decision time.

    The set-up time of ``begin_episode`` (set cover scores all its candidates there) is charged to
    the first decision. A planner's ``episode_info`` (the optimal planner's proof and solve time)
    is kept in ``planner_info``.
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
        if not info["reachable"]:
            record.unreachable_reasons.append(info["reason"])
        done = terminated or truncated
    record.coverage = info["coverage"]
    record.coverage_surface = info["coverage_surface"]
    record.scans, record.steps = info["scans"], info["steps"]
    record.unreachable = info["unreachable"]
    record.success = info["goal_reached"]
    record.path_length_rad, record.path_duration_s = (
        info["path_length_rad"],
        info["path_duration_s"],
    )
    return record


def evaluate(
    agents: Sequence[str], env_kwargs: dict[str, Any], episodes: int, seed: int = 0
) -> list[EpisodeRecord]:
    """Run each agent for ``episodes`` episodes; episode i uses held-out motor i mod n_motors."""
    from agents.env import make_env

    records = []
    for name in agents:
        planner = make_planner(name)
        # a policy fixes the observation and action it was trained with
        policy_kwargs = planner.env_kwargs() if hasattr(planner, "env_kwargs") else {}
        env = make_env(**{**env_kwargs, **policy_kwargs, "plan_paths": True})
        n_motors = len(env.unwrapped.motors)
        for i in tqdm(range(episodes), desc=f"eval {planner.name}", unit="ep"):
            records.append(run_episode(env, planner, seed + i, i % n_motors))
        env.close()
    return records


def mean_std(values: Sequence[float], digits: int = 2) -> str:
    """``mean ± std`` of a metric, as the tables print it."""
    a = np.asarray(values, dtype=np.float64)
    return f"{a.mean():.{digits}f} ± {a.std():.{digits}f}"


def summarise(records: Sequence[EpisodeRecord]) -> list[dict[str, Any]]:
    """One row per agent: mean and std of each metric over its episodes."""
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
            }
        )
    return rows


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    header = list(rows[0])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(row[k]) for k in header) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def plot_coverage(
    records: Sequence[EpisodeRecord], path: Path, goal_pct: float, basis: str = "coverable"
) -> None:
    """Mean coverage after each step, one curve per agent (ended episodes keep their last value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    for agent in dict.fromkeys(r.agent for r in records):
        curves = [r.coverage_per_step for r in records if r.agent == agent]
        length = max(len(c) for c in curves)
        padded = np.array([c + [c[-1]] * (length - len(c)) for c in curves])
        mean, std = padded.mean(axis=0), padded.std(axis=0)
        steps = np.arange(length)
        ax.plot(steps, mean, marker="o", label=agent)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.15)
    ax.axhline(goal_pct, color="grey", linestyle="--", linewidth=1, label=f"goal {goal_pct:.0f} %")
    basis_label = {"coverable": "of the coverable surface", "surface": "of the whole surface"}
    ax.set(xlabel="step (scan attempt)", ylabel=f"coverage Ψ [% {basis_label[basis]}]",
           ylim=(0, 100))  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    atomic_write(path, figure_png(fig))
    plt.close(fig)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vpp-eval", description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    add_version(p)
    p.add_argument(
        "--agent",
        action="append",
        help="random | heuristic | fixed | setcover | optimal | path/to/policy.zip (repeatable; "
        "with --suite the default is all baselines and every shipped policy)",
    )
    p.add_argument("--suite", choices=["returns"], help="run a benchmark suite (agents.suite)")
    p.add_argument(
        "--conditions",
        default=None,
        help="comma-separated suite conditions (default: all; see agents.suite.CONDITIONS)",
    )
    p.add_argument("--time-limit", type=float, default=20.0,
                   help="optimal planner's time limit per part [s]")  # fmt: skip
    p.add_argument("--jobs", type=int, default=1, help="suite conditions run at once (processes)")
    p.add_argument("--fixed-train", type=int, default=8,
                   help="training episodes the fixed sequence is planned on")  # fmt: skip
    add_part_arguments(p)
    p.add_argument("--split", default="heldout", choices=["train", "heldout", "all"], help="split")
    p.add_argument("--episodes", type=int, default=20, help="episodes per agent (with --suite: "
                   "parts per condition)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    p.add_argument("--action", default="3t1r", choices=["3t1r", "3t3r"], help="action variant")
    p.add_argument("--reward", default="dense", choices=["dense", "sparse"], help="reward")
    p.add_argument(
        "--goal-basis",
        default="coverable",
        choices=["coverable", "surface"],
        help="Psi against the coverable ceiling or the whole surface",
    )
    p.add_argument("--out", type=Path, default=Path("runs/eval"), help="output folder")
    p.add_argument(
        "--ray",
        action="store_true",
        help="play the episodes on a Ray cluster (RAY_ADDRESS, or a local one); see "
        "docs/scale-out.md",
    )
    p.add_argument("--ray-address", default=None, help="cluster to join (default: RAY_ADDRESS)")
    p.add_argument("--ray-cpus", type=int, default=None, help="CPUs of a local Ray cluster")
    return p


def _check_agents(parser: argparse.ArgumentParser, names: Sequence[str]) -> None:
    known = [*sorted(PLANNERS), *TRAINED_BASELINES]
    for name in names:
        if name in known:
            continue
        if name.lower().endswith((".pt", ".npz")):  # a scorer or a shape prior: checked on load
            if not Path(name).is_file():
                parser.error(f"--agent {name}: no such file")
        elif not name.lower().endswith(".zip"):
            parser.error(f"--agent {name!r}: not one of {known}, a policy .zip, a scorer .pt nor "
                         "a shape prior .npz")  # fmt: skip
        else:
            check_policy_zip(parser, "--agent", Path(name))
        try:
            make_planner(name)
        except (ValueError, OSError, RuntimeError) as exc:  # no config beside it, bad tensors, ...
            parser.error(f"--agent {name}: {exc}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes {args.episodes} must be >= 1")
    _check_agents(parser, args.agent or [])
    check_output_dir(parser, "--out", args.out)
    if args.suite:
        return _main_suite(parser, args, argv)
    if not args.agent:
        parser.error("--agent is required (or run a --suite)")
    check_parts(parser, args, [args.split])
    env_kwargs = {
        "motors": str(args.motors) if args.motors else None,
        "units": args.units,
        "split": args.split,
        "action_type": args.action,
        "reward": args.reward,
        "goal_basis": args.goal_basis,
    }
    if ray_requested(args.ray):
        from agents.ray_eval import evaluate_on_ray

        try:
            records = evaluate_on_ray(
                args.agent, env_kwargs, args.episodes, args.seed, args.ray_address, args.ray_cpus
            )
        except RayUnavailableError as exc:
            parser.error(str(exc))
    else:
        records = evaluate(args.agent, env_kwargs, args.episodes, args.seed)
    rows = summarise(records)
    table = markdown_table(rows)
    command = "vpp-eval " + command_args(argv)
    atomic_write(
        args.out / "eval.json",
        json.dumps(
            {
                "command": command,
                "env": env_kwargs,
                "summary": rows,
                "episodes": [asdict(r) for r in records],
            },
            indent=1,
        ).encode(),
    )
    atomic_write(args.out / "eval.md", f"`{command}`\n\n{table}".encode())
    plot_coverage(records, args.out / "coverage_vs_scans.png", goal_pct=90.0, basis=args.goal_basis)
    plot_scans_needed(records, args.out / "scans_needed.png", goal_pct=90.0, basis=args.goal_basis)
    print(table)
    return 0


def _main_suite(
    parser: argparse.ArgumentParser, args: argparse.Namespace, argv: Sequence[str] | None
) -> int:
    from agents.cycle_time import CycleTimeModel
    from agents.nextview import POLICY_DIR
    from agents.suite import BASELINES, CONDITIONS, SuiteError, run_suite, write_suite

    if args.time_limit <= 0 or args.fixed_train < 1:
        parser.error("--time-limit must be > 0 and --fixed-train >= 1")
    if args.motors is not None or args.ray:
        # the suite generates its own held-out parts per condition and runs them in processes
        parser.error("--suite takes no --motors (it generates its parts) and no --ray")
    agents = args.agent or [*BASELINES, *(str(p) for p in sorted(POLICY_DIR.glob("*.zip")))]
    conditions = args.conditions.split(",") if args.conditions else list(CONDITIONS)
    try:
        env_kwargs = {"goal_basis": args.goal_basis}
        result = run_suite(agents, conditions, args.episodes, args.seed, args.time_limit,
                           args.fixed_train, env_kwargs=env_kwargs, jobs=args.jobs)  # fmt: skip
    except SuiteError as exc:
        parser.error(str(exc))
    command = "vpp-eval " + command_args(argv)
    print(write_suite(result, args.out, command, CycleTimeModel.load()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
