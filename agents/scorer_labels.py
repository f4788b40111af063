"""Oracle labels for a learned next-view scorer: what every candidate view would add, per state.

A scorer learns, from the cloud alone, what the simulator's oracle knows from the mesh. The
oracle is cheap: the coverage model tells for each candidate view which surface samples it
measures (``Coverage.visible_mask``), so in any state of an episode the marginal gain of every
candidate is one masked count. This module plays episodes on training parts (random clampings,
any motorgen condition) and records, at every state:

- the observation the planner will see (the environment's own encoding: cloud + progress),
- ``gain[k]``: coverage Psi [% points] candidate ``k`` would add (``agents.policies.candidates``),
- ``reachable[k]``: whether the cell can take candidate ``k`` from the current configuration,
- ``togo[k]``: views a greedy completion needs after taking ``k`` to reach the goal (for the
  ``togo_top`` candidates of highest gain; NaN elsewhere), the one-step-lookahead value that lets
  a scorer prefer a view that sets up a short finish over the single largest gain.

States come from the oracle's own greedy choice, with probability ``epsilon`` a random reachable
candidate instead, so the data also holds states off the greedy path (a learned planner will
visit them). With ``planner`` (a trained scorer's ``.pt``) the episodes follow that scorer's best
reachable pick instead (one DAgger round: the states a learned planner visits itself, labelled
by the oracle, which an oracle-driven data set under-represents). Every episode is seeded by
(motor, seed): the same call gives the same arrays.

``vpp-label --motors DIR --out labels/ --episodes-per-motor 4`` writes one ``.npz`` shard per
motor and seed, resumable (existing shards are kept); ``--ray`` labels on a Ray cluster as tasks
whose arrays come back to the driver, which writes them (no shared file system needed).
"""

from __future__ import annotations

import argparse
import io
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.cli_checks import HelpFormatter, add_version, check_output_dir, command_args
from agents.env.inspect_env import EnvConfig
from agents.env.placement import PLACEMENTS
from agents.policies.candidates import CandidateViews
from agents.process_pool import torch_safe_pool
from motorgen.export import atomic_write
from motorgen.ray_cluster import RayUnavailableError, init_ray, ray_requested

__all__ = ["LabelConfig", "greedy_views_to_goal", "label_episode", "main", "shard_name"]


@dataclass(frozen=True)
class LabelConfig:
    """How labels are made.

    Attributes:
        env: environment arguments (motors, split, placement, n_points, n_samples, ...).
        epsilon: share of steps that take a random reachable candidate instead of the greedy one.
        togo_top: candidates per state whose greedy completion is counted (by highest gain).
        candidates: the candidate grid.
        planner: a scorer's ``.pt`` whose best reachable pick drives the episodes (DAgger), or
            None for the oracle's greedy pick.
    """

    env: dict[str, Any] = field(default_factory=dict)
    epsilon: float = 0.3
    togo_top: int = 16
    candidates: CandidateViews = field(default_factory=CandidateViews)
    planner: str | None = None


def greedy_views_to_goal(
    masks: np.ndarray, covered: np.ndarray, goal_count: float, cap: int
) -> int:
    """Views greedy set cover needs from ``covered`` until ``goal_count`` samples; ``cap + 1`` if
    it cannot get there within ``cap`` views (the samples are the counted ones only).

    Args:
        masks: (V, S) bool visibility of the views it may pick.
        covered: (S,) bool samples covered already.
        goal_count: covered samples needed.
        cap: most views to try.
    """
    have = float(np.count_nonzero(covered))
    if have >= goal_count:
        return 0
    # only the uncovered samples matter: after the first scans that is a small part of the matrix
    open_masks = masks[:, ~covered].astype(np.float32)
    remaining = np.ones(open_masks.shape[1], dtype=np.float32)
    for n in range(1, cap + 1):
        gains = open_masks @ remaining
        best = int(np.argmax(gains))
        if gains[best] <= 0.0:
            break
        have += float(gains[best])
        if have >= goal_count:
            return n
        remaining *= 1.0 - open_masks[best]
    return cap + 1


class _Oracle:
    """Per-clamping caches of what each absolute view measures and whether the cell takes it.

    Visibility depends only on the view and the part; reachability is taken from the joints at
    the first query of a view (IK picks the branch nearest the current joints, and whether some
    branch is free barely depends on them): the labels' ``reachable`` only masks the loss, and a
    pick the cell then refuses is an unreachable step like any planner's.
    """

    def __init__(self, env: Any, candidates: CandidateViews) -> None:
        self.env, self.candidates = env, candidates
        self._cache: dict[tuple[int, int], tuple[np.ndarray, bool]] = {}
        self.counted = env.counted_samples()

    def _measure(self, view: Any) -> tuple[np.ndarray, bool]:
        env = self.env
        T_base_camera = env.T_base_camera(view)
        T_base_object = env.cell.T_base_object(view.turntable_deg)
        mask = env.assets.coverage.visible_mask(np.linalg.solve(T_base_object, T_base_camera))
        reach = env.cell.reach(T_base_camera, view.turntable_deg, env.q)
        return mask[self.counted], bool(reach.ok)

    def state(self) -> tuple[list[Any], np.ndarray, np.ndarray]:
        """Views, visibility (K, S_counted) bool and reachability (K,) of every candidate now."""
        env, cand = self.env, self.candidates
        views = cand.views(env.ranges, env.turntable_deg)
        start = round(env.turntable_deg / cand.turn_step_deg)
        masks, reachable = [], np.zeros(len(views), dtype=bool)
        for k, view in enumerate(views):
            key = (k // cand.n_turns, (start + k % cand.n_turns) % cand.n_turns)
            if key not in self._cache:
                self._cache[key] = self._measure(view)
            mask, reachable[k] = self._cache[key]
            masks.append(mask)
        return views, np.stack(masks), reachable


def _play(env: Any, oracle: _Oracle, obs: dict[str, np.ndarray], rng: np.random.Generator,
          config: LabelConfig, rows: dict[str, list[Any]], episode: int,
          scorer: Any = None) -> None:  # fmt: skip
    """One episode from ``obs`` (just after a reset), its states appended to ``rows``; ``scorer``
    (a ``ScorerNet``) picks instead of the oracle when given."""
    n_counted = int(np.count_nonzero(oracle.counted))
    goal = env.config.goal_pct / 100.0 * n_counted
    done = False
    while not done:
        views, masks, reachable = oracle.state()
        covered = env.assets.coverage.covered[oracle.counted]
        gain = 100.0 * np.count_nonzero(masks & ~covered, axis=1) / n_counted
        togo = np.full(len(views), np.nan, dtype=np.float32)
        usable = masks[reachable]
        left = env.config.max_steps - env.steps - 1
        ranked = np.argsort(-np.where(reachable, gain, -1.0), kind="stable")
        for k in ranked[: config.togo_top]:
            if reachable[k]:
                togo[k] = greedy_views_to_goal(usable, covered | masks[k], goal, left)
        rows["cloud"].append(obs["cloud"].astype(np.float16))
        rows["progress"].append(obs["progress"])
        rows["gain"].append(gain.astype(np.float32))
        rows["reachable"].append(reachable)
        rows["togo"].append(togo)
        rows["episode"].append(episode)
        if not reachable.any():
            break
        options = np.flatnonzero(reachable)
        if rng.random() < config.epsilon:
            pick = int(rng.choice(options))
        elif scorer is None:
            pick = int(ranked[0])
        else:
            scores = scorer.scores(obs)
            pick = int(options[np.argmax(scores[options])])
        obs, _, terminated, truncated, _ = env.step(env.action_for(views[pick]))
        done = terminated or truncated


def label_episode(
    env: Any,
    motor_index: int,
    seed: int,
    config: LabelConfig,
    repeats: int = 3,
    scorer: Any = None,
) -> dict[str, np.ndarray]:
    """``repeats`` labelled episodes of one part in one clamping (drawn from ``seed``), played
    by ``scorer`` (a ``ScorerNet``) when given, else by the oracle.

    The clamping's coverage ceiling and the candidates' visibility cost seconds and do not depend
    on the path, so the episodes after the first (other random picks) come almost free.

    Returns:
        The arrays of every state (see the module docstring); ``episode`` numbers the episodes.
    """
    obs, info = env.reset(seed=seed, options={"motor_index": motor_index})
    placement = env.placement
    oracle = _Oracle(env, config.candidates)
    rows: dict[str, list[Any]] = {
        k: [] for k in ("cloud", "progress", "gain", "reachable", "togo", "episode")
    }
    for repeat in range(repeats):
        if repeat:
            options = {"motor_index": motor_index, "placement": placement}
            obs, info = env.reset(seed=seed + repeat, options=options)
        rng = np.random.default_rng([seed, motor_index, repeat])
        _play(env, oracle, obs, rng, config, rows, repeat, scorer)
    arrays = {k: np.stack(v) for k, v in rows.items()}
    arrays["placement"] = np.array([str(placement.as_info())])
    arrays["motor_id"] = np.array([info["motor_id"]])
    return arrays


def shard_name(motor_id: str, seed: int) -> str:
    return f"{motor_id}_s{seed}.npz"


_ENVS: dict[str, Any] = {}
_SCORERS: dict[str, Any] = {}


def _label_task(config: LabelConfig, motor_index: int, seed: int) -> tuple[str, bytes]:
    """One shard as (file name, npz bytes): the unit of work for a process pool or a Ray task."""
    key = repr(sorted(config.env.items()))
    if key not in _ENVS:  # one environment per worker process: its cell and scanner take seconds
        import torch

        from agents.env import make_env

        torch.set_num_threads(1)
        _ENVS[key] = make_env(**{**config.env, "plan_paths": False}).unwrapped
    env = _ENVS[key]
    scorer = None
    if config.planner is not None:
        from agents.policies.scorer import load_scorer

        if config.planner not in _SCORERS:
            _SCORERS[config.planner] = load_scorer(config.planner)[0]
        scorer = _SCORERS[config.planner]
    arrays = label_episode(env, motor_index, seed, config, scorer=scorer)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return shard_name(str(arrays["motor_id"][0]), seed), buffer.getvalue()


def _todo(config: LabelConfig, out: Path, episodes: int, seed: int) -> list[tuple[int, int]]:
    from agents.env import MotorSet

    motors = MotorSet(Path(config.env["motors"]), config.env.get("split", "train"))
    jobs = []
    for index, entry in enumerate(motors.entries):
        for e in range(episodes):
            s = seed + 1000 * e + index
            if not (out / shard_name(entry.motor_id, s)).is_file():
                jobs.append((index, s))
    return jobs


def label_dataset(
    config: LabelConfig,
    out: Path,
    episodes: int,
    seed: int = 0,
    workers: int = 1,
    use_ray: bool = False,
) -> int:
    """Label ``episodes`` episodes per motor of the split into ``out``; returns shards written."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "labels.json", _config_json(config, episodes, seed))
    jobs = _todo(config, out, episodes, seed)
    bar = tqdm(total=len(jobs), unit="episode", desc="vpp-label")
    if use_ray:
        ray = init_ray()
        task = ray.remote(num_cpus=1)(_label_task)
        pending = [task.remote(config, i, s) for i, s in jobs]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            name, data = ray.get(ready[0])
            atomic_write(out / name, data)
            bar.update()
    elif workers > 1:
        with torch_safe_pool(workers) as pool:  # the --planner check loaded torch here
            indices, seeds = [i for i, _ in jobs], [s for _, s in jobs]
            for name, data in pool.map(_label_task, [config] * len(jobs), indices, seeds):
                atomic_write(out / name, data)
                bar.update()
    else:
        for i, s in jobs:
            name, data = _label_task(config, i, s)
            atomic_write(out / name, data)
            bar.update()
    bar.close()
    return len(jobs)


def _config_json(config: LabelConfig, episodes: int, seed: int) -> bytes:
    return json.dumps(
        {"config": asdict(config), "episodes_per_motor": episodes, "seed": seed}, indent=1
    ).encode()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vpp-label",
        description=__doc__.splitlines()[0],
        formatter_class=HelpFormatter,
    )
    add_version(p)
    p.add_argument("--motors", type=Path, required=True, help="motorgen folder (training parts)")
    p.add_argument("--out", type=Path, required=True, help="folder of the .npz shards")
    p.add_argument("--split", default="train", choices=["train", "heldout", "all"])
    p.add_argument(
        "--placement",
        default="random",
        choices=sorted(PLACEMENTS),
        help="how the parts lie in the clamp (agents.env.placement.PLACEMENTS)",
    )
    p.add_argument(
        "--n-points",
        type=int,
        default=EnvConfig.n_points,
        help="observation rows (the scorer's n_points)",
    )
    p.add_argument("--episodes-per-motor", type=int, default=4)
    p.add_argument("--epsilon", type=float, default=LabelConfig.epsilon)
    p.add_argument("--n-samples", type=int, default=3000, help="coverage samples per part")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--planner",
        type=Path,
        help="a scorer .pt whose picks drive the episodes (a DAgger round); default the oracle",
    )
    p.add_argument("--workers", type=int, default=1, help="local processes")
    p.add_argument("--ray", action="store_true", help="label on Ray (RAY_ADDRESS or local)")
    return p


def _check_planner(parser: argparse.ArgumentParser, path: Path, n_points: int) -> None:
    """Exit 2 with one line unless ``path`` loads as a scorer for clouds of ``n_points`` rows
    (before any worker starts: a worker that cannot load it would fail with a traceback).
    The loaded net serves this process's own episodes (``_SCORERS``)."""
    from agents.policies.load import PolicyError
    from agents.policies.scorer import load_scorer

    try:
        net, _ = load_scorer(path)
    except PolicyError as exc:
        parser.error(f"--planner: {exc}")
    if net.config.n_points != n_points:
        parser.error(f"--planner {path}: the scorer reads {net.config.n_points}-point clouds, "
                     f"--n-points is {n_points}")  # fmt: skip
    _SCORERS[str(path.resolve())] = net


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``vpp-label``; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not (args.motors / "manifest.jsonl").is_file():
        parser.error(f"--motors {args.motors}: no manifest.jsonl (run motorgen first)")
    if args.episodes_per_motor < 1 or args.workers < 1 or not 0.0 <= args.epsilon <= 1.0:
        parser.error("--episodes-per-motor and --workers must be >= 1, --epsilon in [0, 1]")
    planner = None
    if args.planner is not None:
        _check_planner(parser, args.planner, args.n_points)
        planner = str(args.planner.resolve())
    check_output_dir(parser, "--out", args.out)
    env = {"motors": str(args.motors.resolve()), "split": args.split,
           "placement": args.placement, "n_samples": args.n_samples,
           "n_points": args.n_points}  # fmt: skip
    config = LabelConfig(env=env, epsilon=args.epsilon, planner=planner)
    try:
        n = label_dataset(config, args.out, args.episodes_per_motor, args.seed,
                          workers=args.workers,
                          use_ray=ray_requested(args.ray))  # fmt: skip
    except RayUnavailableError as exc:
        parser.error(str(exc))
    command = command_args(argv)
    print(f"vpp-label: {n} shards written to {args.out} ({command})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
