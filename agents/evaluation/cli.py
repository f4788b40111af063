"""Evaluate view planners on held-out motors: the results table of the project, and its plot.

``vpp-eval --agent heuristic --agent setcover --motors out/ --split heldout --episodes 20``
prints a Markdown table and writes ``<out>/eval.json``, ``<out>/eval.md`` and
``<out>/coverage_vs_scans.png`` and ``<out>/scans_needed.png`` (``agents.evaluation.plots``).
``--motors`` is a motorgen directory or a folder of a user's own STL/PLY/OBJ parts (``--units``,
ids from file names). Evaluation always plans joint paths (OMPL), whatever training did.
With ``--ray`` (or ``RAY_ADDRESS`` set) the episodes are played by actors on a Ray cluster
(``agents.evaluation.ray_eval``): the same table, decision times aside.

``vpp-eval --suite returns --episodes 5`` runs the returns benchmark instead
(``agents.evaluation.suite``): every baseline, the default planner and every shipped policy (or
the ``--agent``s named) on 5 held-out parts of each condition (``--conditions``), with a
cycle-time column (``assets/cycle``).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from agents.common.cli_checks import (
    HelpFormatter,
    add_version,
    check_output_dir,
    check_policy_zip,
    command_args,
)
from agents.common.tables import markdown_table
from agents.env.part_args import add_part_arguments, check_parts
from agents.evaluation.condition_metrics import condition_table
from agents.evaluation.episode import evaluate, summarise
from agents.evaluation.planners import agent_names, make_planner
from agents.evaluation.plots import plot_calibration, plot_coverage, plot_scans_needed
from agents.evaluation.stopping import STOPS, parse_stop
from agents.planning.registry import LOADERS
from motorgen.export import atomic_write
from motorgen.ray_cluster import RayUnavailableError, ray_requested

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vpp-eval", description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    add_version(p)
    p.add_argument(
        "--agent",
        action="append",
        help="random | heuristic | fixed | setcover | optimal | shape_prior | path/to/policy.zip "
        "| path/to/prior.npz (repeatable; with --suite the default is all baselines, the default "
        "planner and every shipped policy)",
    )
    p.add_argument("--suite", choices=["returns"],
                   help="run a benchmark suite (agents.evaluation.suite)")  # fmt: skip
    p.add_argument(
        "--conditions",
        default=None,
        help="comma-separated suite conditions (default: all; see "
        "agents.env.conditions.CONDITIONS)",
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
    p.add_argument(
        "--stop",
        default=None,
        help="what ends an episode: oracle (the true coverage reaches the goal: the "
        "default, no estimate recorded), estimate (the coverage estimate's stop rule, "
        "as the service's done; estimate@0.95: at confidence 0.95 instead of 0.98), fixed "
        "or change (model-free baselines); with --suite "
        "a comma-separated list, each agent once per stop (agents.evaluation.stopping)",
    )
    p.add_argument("--artefacts", default="none", choices=["none", "realistic"],
                   help="scanner artefacts on the clouds the planners see (coverage is counted "
                   "on the true part either way)")  # fmt: skip
    p.add_argument("--condition-report", action="store_true",
                   help="a condition report at each episode's end: its tags and component states "
                   "in eval.json, precision and recall per tag in the summary and eval.md "
                   "(agents.inspection.condition; no --ray)")  # fmt: skip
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
    """Refuse an agent that is no baseline and no loadable planner file, naming the flag."""
    for name in names:
        if name in agent_names():
            continue
        path = Path(name)
        if path.suffix.lower() not in LOADERS:
            parser.error(f"--agent {name!r}: not one of {agent_names()}, a policy .zip nor a "
                         "shape prior .npz")  # fmt: skip
        if path.suffix.lower() == ".zip":
            check_policy_zip(parser, "--agent", path)
        elif not path.is_file():
            parser.error(f"--agent {name}: no such file")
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
    stops = args.stop.split(",") if args.stop else []
    bad = [stop for stop in stops if not _is_stop(stop)]
    if bad or (len(stops) > 1 and not args.suite):
        parser.error(f"--stop {args.stop}: one of {list(STOPS)} or estimate@C with C in (0.5, 1) "
                     "(a comma-separated list only with --suite)")  # fmt: skip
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
        "artefacts": args.artefacts,
    }
    if ray_requested(args.ray):
        from agents.evaluation.ray_eval import evaluate_on_ray

        try:
            if stops or args.condition_report:
                parser.error("--stop and --condition-report take no --ray (they run in this "
                             "process)")  # fmt: skip
            records = evaluate_on_ray(
                args.agent, env_kwargs, args.episodes, args.seed, args.ray_address, args.ray_cpus
            )
        except RayUnavailableError as exc:
            parser.error(str(exc))
    else:
        records = evaluate(args.agent, env_kwargs, args.episodes, args.seed,
                           stops[0] if stops else None, args.condition_report)  # fmt: skip
    rows = summarise(records)
    table = markdown_table([{k: v for k, v in row.items() if k != "condition"} for row in rows])
    if args.condition_report:
        table += "\n\n" + condition_table(rows)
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
    if any(r.estimates for r in records):
        plot_calibration(records, args.out / "calibration.png")
    print(table)
    return 0


def _main_suite(
    parser: argparse.ArgumentParser, args: argparse.Namespace, argv: Sequence[str] | None
) -> int:
    from agents.env.conditions import CONDITIONS
    from agents.evaluation.cycle_time import CycleTimeModel
    from agents.evaluation.suite import SuiteError, default_agents, run_suite, write_suite

    stops = args.stop.split(",") if args.stop else []
    if args.time_limit <= 0 or args.fixed_train < 1:
        parser.error("--time-limit must be > 0 and --fixed-train >= 1")
    if args.motors is not None or args.ray:
        # the suite generates its own held-out parts per condition and runs them in processes
        parser.error("--suite takes no --motors (it generates its parts) and no --ray")
    agents = args.agent or default_agents()
    conditions = args.conditions.split(",") if args.conditions else list(CONDITIONS)
    try:
        env_kwargs = {"goal_basis": args.goal_basis, "artefacts": args.artefacts}
        result = run_suite(agents, conditions, args.episodes, args.seed, args.time_limit,
                           args.fixed_train, env_kwargs=env_kwargs, jobs=args.jobs,
                           stops=stops, condition_report=args.condition_report)  # fmt: skip
    except SuiteError as exc:
        parser.error(str(exc))
    command = "vpp-eval " + command_args(argv)
    print(write_suite(result, args.out, command, CycleTimeModel.load()))
    return 0


def _is_stop(name: str) -> bool:
    """Whether ``name`` names a stop (``parse_stop``)."""
    try:
        parse_stop(name)
    except ValueError:
        return False
    return True


if __name__ == "__main__":
    raise SystemExit(main())
