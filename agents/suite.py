"""The returns benchmark: planners on held-out parts under named conditions of part and clamping.

``vpp-eval --suite returns`` runs every planner on every condition of ``CONDITIONS`` and writes
``suite.json``, ``suite.md`` and ``suite_scans.png`` (scans per condition and planner). Each
condition is one row of a table: motorgen's generation options of its parts
(``motorgen.generate.GenerationOptions``: condition, family, scale) and the placement
distribution of their clamping. Its parts are generated on demand with
``motorgen.generate.generate`` into the cache (``agents.assets.cache_dir("returns-suite")``, one
dataset per options, grown as more parts are asked for), so a run needs no data set; the suite
plays their held-out split (by seed), which no shipped policy was trained on.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.assets import cache_dir
from agents.baselines import (
    FixedPlan,
    FixedPlanner,
    OptimalPlanner,
    Planner,
    plan_fixed_sequence,
)
from agents.cycle_time import CycleTimeModel
from agents.decision_spread import plot_decision_spread, spread_markdown, spread_table
from agents.env.motors import split_of
from agents.env.placement import NOMINAL, PLACEMENTS, Placement, PlacementDistribution
from agents.evaluate import EpisodeRecord, make_planner, markdown_table, mean_std, run_episode
from agents.process_pool import torch_safe_pool
from motorgen.export import atomic_write, figure_png
from motorgen.generate import GenerationOptions
from motorgen.options import SIZE_CLASSES

__all__ = [
    "BASELINES",
    "CONDITIONS",
    "FIXED_TRAINING",
    "Condition",
    "SuiteError",
    "SuiteResult",
    "condition_motors",
    "fixed_plan",
    "plot_suite",
    "run_suite",
    "suite_rows",
    "write_suite",
]

SUITE_SEED = 2026  # motorgen run seed of the suite's parts (its held-out seeds are unseen)


class SuiteError(ValueError):
    """Bad suite arguments: an unknown condition or agent, or a count below one."""


@dataclass(frozen=True)
class Condition:
    """A named condition: how its parts are made (motorgen's options) and how they lie in the
    clamp."""

    parts: GenerationOptions
    placement: Placement | PlacementDistribution


_TURNED = PlacementDistribution(yaw_deg=(0.0, 360.0), offset_m=(0.0, 0.0), poses=("side",))
# small / large: the outer ends of motorgen's car (0.7-1.0) and truck (1.0-1.4) size classes, so
# the condition is clearly off the nominal size rather than a class that includes scale 1
_SMALL = (SIZE_CLASSES["car"][0], 0.85)
_LARGE = (1.20, SIZE_CLASSES["truck"][1])
_MIXED = GenerationOptions(condition="returns", family="mixed", scale=SIZE_CLASSES["all"])
CONDITIONS: dict[str, Condition] = {
    "nominal": Condition(GenerationOptions(), NOMINAL),
    "turned": Condition(GenerationOptions(), _TURNED),
    "flipped": Condition(GenerationOptions(), Placement(yaw_deg=180.0)),
    "standing": Condition(GenerationOptions(), Placement(pose="standing")),
    "small": Condition(GenerationOptions(scale=_SMALL), NOMINAL),
    "large": Condition(GenerationOptions(scale=_LARGE), NOMINAL),
    "damaged": Condition(GenerationOptions(condition="returns"), NOMINAL),
    "other-family": Condition(GenerationOptions(family="offset"), NOMINAL),
    "mixed": Condition(_MIXED, PLACEMENTS["random"]),
}

# What the fixed sequence is planned on: the training split of the widest distribution the suite
# draws from (returns, both families, every size, random clamping), i.e. what a cell programmer
# who has seen the returns stream would teach. Planned on nominal parts only, it would be tuned
# to the one condition it is least needed on, and its losses elsewhere would measure that choice
# rather than the limit of an open-loop program.
FIXED_TRAINING = Condition(_MIXED, PLACEMENTS["random"])

BASELINES = ("random", "heuristic", "fixed", "setcover", "optimal")


def _options_key(options: GenerationOptions) -> str:
    scale = "1" if options.scale is None else "{:g}-{:g}".format(*options.scale)
    return f"{options.condition}-{options.family}-s{scale}"


def condition_motors(
    options: GenerationOptions, n: int, split: str = "heldout", root: Path | None = None
) -> Path:
    """A motorgen dataset (run seed ``SUITE_SEED``, ``options``) holding at least ``n`` motors of
    ``split``; generated with ``motorgen.generate.generate`` and cached.

    The dataset is motors 0..k-1 of the run, k the index of the n-th motor of the split plus one
    (a motor's split follows from its seed alone), so its first parts of a split, and their
    cached ceilings, are the same whatever ``n``; a later call with a larger ``n`` grows it.
    """
    from motorgen.generate import generate
    from motorgen.sampling import motor_seed

    out = (root or cache_dir("returns-suite")) / f"{_options_key(options)}-r{SUITE_SEED}"
    indices = [i for i in range(100 * n) if split_of(motor_seed(SUITE_SEED, i)) == split][:n]
    generate(out, indices[-1] + 1, SUITE_SEED, workers=1, options=options)
    return out


@dataclass
class SuiteResult:
    """What a suite run produced: episodes per condition (and the fixed plan, if one ran)."""

    records: dict[str, list[EpisodeRecord]] = field(default_factory=dict)
    fixed_plan: FixedPlan | None = None


def fixed_plan(train_episodes: int, root: Path | None) -> FixedPlan:
    """The fixed sequence, planned once on training parts and placements (cached on disk)."""
    from agents.env import make_env

    key = f"{_options_key(FIXED_TRAINING.parts)}-r{SUITE_SEED}-e{train_episodes}"
    path = (root or cache_dir("returns-suite")) / f"fixed-{key}.json"
    if path.is_file():
        return FixedPlan.load(path)
    motors = condition_motors(FIXED_TRAINING.parts, train_episodes, "train", root)
    env = make_env(motors=str(motors), split="train", placement=FIXED_TRAINING.placement)
    plan = plan_fixed_sequence(env.unwrapped, train_episodes, seed=SUITE_SEED)
    env.close()
    plan.save(path)
    return plan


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
    records = []
    for name in job.agents:
        planner = _make_planner(name, job)
        kwargs = {**base, **(planner.env_kwargs() if hasattr(planner, "env_kwargs") else {})}
        key = tuple(sorted((k, repr(v)) for k, v in kwargs.items()))
        env = envs.get(key) or envs.setdefault(key, make_env(**kwargs))
        n = len(env.unwrapped.motors)
        for i in tqdm(range(job.parts), desc=f"{job.condition} {planner.name}", unit="part"):
            records.append(run_episode(env, planner, job.seed + i, i % n))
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
) -> SuiteResult:
    """Run ``agents`` on ``parts`` held-out parts of each condition (every move planned).

    Episode i of a condition is held-out part i with reset seed ``seed + i``: every planner sees
    the same parts in the same clamping. The results do not depend on ``jobs``.

    Args:
        agents: baseline names (``BASELINES``), policy ``.zip``, scorer ``.pt`` and shape prior
            ``.npz`` paths.
        conditions: names of ``CONDITIONS``.
        parts: held-out parts per condition.
        seed: reset seed of the first episode.
        time_limit_s: the optimal planner's time limit per part [s].
        train_episodes: training episodes (part x placement) the fixed sequence is planned on.
        root: cache folder of the parts and the fixed plan (default under ``$MOTORVPP_CACHE``).
        env_kwargs: further environment arguments (goal, samples, ...).
        jobs: conditions run at once, each in its own process.
    """
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise SuiteError(f"unknown condition(s) {unknown}: use {list(CONDITIONS)}")
    is_file = [a.lower().endswith((".zip", ".pt", ".npz")) and Path(a).is_file() for a in agents]
    bad = [a for a, f in zip(agents, is_file, strict=True) if a not in BASELINES and not f]
    if bad:
        raise SuiteError(
            f"agent(s) {bad}: not one of {BASELINES}, an existing policy .zip, scorer .pt "
            "nor shape prior .npz"
        )
    if parts < 1 or jobs < 1:
        raise SuiteError(f"parts per condition ({parts}) and jobs ({jobs}) must be >= 1")
    result = SuiteResult()
    # the parts first, here: conditions that share generation options (nominal, turned, flipped,
    # standing) share one dataset, and two processes may not write one dataset at once
    for name in conditions:
        condition_motors(CONDITIONS[name].parts, parts, "heldout", root)
    if "fixed" in agents:  # planned before any condition runs: once, whatever the conditions
        result.fixed_plan = fixed_plan(train_episodes, root)
    todo = [_Job(name, tuple(agents), result.fixed_plan, parts, seed, time_limit_s, root,
                 dict(env_kwargs or {})) for name in conditions]  # fmt: skip
    if jobs == 1 or len(todo) == 1:
        outcomes = [_run_condition(job) for job in todo]
    else:
        with torch_safe_pool(jobs) as pool:  # a scorer may have been loaded here to check it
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


# Okabe & Ito's colour-blind-safe palette (Color Universal Design), black last
_PALETTE = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000")


def plot_suite(result: SuiteResult, path: Path) -> None:
    """Mean scans (+- std) per condition, one bar per planner; a hatched bar missed the goal on
    some part."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conditions = list(result.records)
    agents = list(dict.fromkeys(r.agent for rs in result.records.values() for r in rs))
    width = 0.8 / max(len(agents), 1)
    fig, ax = plt.subplots(figsize=(2.8 + 1.3 * len(conditions), 4.2), dpi=120)
    for k, agent in enumerate(agents):
        for c, condition in enumerate(conditions):
            rs = [r for r in result.records[condition] if r.agent == agent]
            if not rs:
                continue
            scans = np.array([r.scans for r in rs], dtype=float)
            failed = not all(r.success for r in rs)
            ax.bar(c + (k - (len(agents) - 1) / 2) * width, scans.mean(), width,
                   yerr=scans.std(), color=_PALETTE[k % len(_PALETTE)], edgecolor="black",
                   linewidth=0.5, hatch="//" if failed else None, capsize=2,
                   label=agent if c == 0 else None)  # fmt: skip
    ax.set_xticks(range(len(conditions)), conditions)
    ax.set(ylabel="scans per part (mean ± std)", title="returns suite: scans to the goal")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0),
              title="hatched: goal missed\non some part", title_fontsize=7)  # fmt: skip
    fig.tight_layout()
    atomic_write(path, figure_png(fig))
    plt.close(fig)


def _condition_record(condition: Condition) -> dict[str, Any]:
    parts = condition.parts
    return {"condition": parts.condition, "family": parts.family, "scale": parts.scale,
            "placement": repr(condition.placement)}  # fmt: skip


def write_suite(result: SuiteResult, out: Path, command: str, cycle: CycleTimeModel) -> str:
    """Write suite.json / suite.md / suite_scans.png into ``out`` (and, with the ``turned``
    condition, decision_spread.png and its table: do the views follow the part?); returns the
    Markdown tables."""
    rows = suite_rows(result, cycle)
    table = markdown_table(rows) if rows else "(no condition ran)\n"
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
        plot_suite(result, out / "suite_scans.png")
    return table + spread
