"""Fit the coverage estimate's calibration on training parts: ``vpp-calibrate-estimate``.

Plays planners on the training split of the returns suite's conditions, on parts outside the
default prior's library (``--skip``: its first parts per condition are the library's, which the
hypotheses fit far better than any new part), with the episode running
to ``--max-scans`` whatever the coverage (``end_at_goal=False``), and records after every scan the
estimate's features (``agents.inspection.CoverageEstimator.features``), the true coverage and the
cloud's occupied voxels. From them it fits the calibration (``agents.inspection.calibration``) and
tunes the model-free stops the evaluation compares with: ``fixed_n``, the smallest scan count that
reaches the goal on >= 98 % of the episodes, and ``change_pct``, the largest "new occupied voxels
below X %" threshold whose stops are premature on <= 2 % of the episodes (in the spirit of
MA-SCVP's frontier-change stop). Held-out parts are never played here.

    vpp-calibrate-estimate --parts 12 --out assets/inspection/coverage_calibration.json
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.common.cli_checks import HelpFormatter, add_version, check_output_file, command_args
from agents.env.conditions import CONDITIONS, condition_motors
from agents.inspection import Calibration, CoverageEstimator
from agents.inspection.calibration import fit_calibration
from agents.planning.registry import DEFAULT_POLICY
from agents.planning.shape_prior.default import PARTS_PER_FOLDER
from motorgen.export import atomic_write

__all__ = ["collect", "main", "merge_samples", "tune_change_pct", "tune_fixed_n"]

DEFAULT_CONDITIONS = ("nominal", "turned", "standing", "small", "large", "damaged", "mixed")
DEFAULT_AGENTS = ("shape_prior", "heuristic", "ppo_dense_3t1r", "random")


def collect(
    estimator: CoverageEstimator,
    agents: Sequence[str],
    conditions: Sequence[str],
    parts: int,
    max_scans: int = 10,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    skip: int = 0,
) -> dict[str, np.ndarray]:
    """Per scan: ``raw``, ``spread``, ``fit_mm``, ``size``, ``standing``, ``unexplained``,
    ``truth``, ``voxels``, ``scan``, ``episode``, ``group`` (the condition), ``agent``,
    ``evidence`` and ``primary``; on the parts ``skip`` to ``skip + parts - 1`` of each
    condition. A scan read with ``rays`` evidence (off the prior's candidates, ray cast) is
    read again as a prior without meshes reads it (``cloud`` evidence, ``primary`` False), so
    that both evidences are calibrated on the same episodes."""
    from agents.env import make_env
    from agents.evaluation.planners import make_planner

    rows: dict[str, list] = {k: [] for k in ("raw", "spread", "fit_mm", "size", "standing",
                                             "unexplained", "truth", "voxels",
                                             "scan", "episode", "group", "agent",
                                             "evidence", "primary")}  # fmt: skip
    blind = CoverageEstimator(estimator.prior.without_sight(), estimator.calibration)
    episode = 0
    artefacts = (env_kwargs or {}).get("artefacts", "none")
    for name in conditions:
        condition = CONDITIONS[name]
        motors = condition_motors(condition.parts, skip + parts, "train")
        for agent in agents:
            planner = make_planner(agent)
            kwargs = {**(env_kwargs or {}), **planner.env_kwargs()} if hasattr(
                planner, "env_kwargs") else dict(env_kwargs or {})  # fmt: skip
            env = make_env(**kwargs, motors=str(motors), split="train",
                           placement=condition.placement, end_at_goal=False,
                           max_steps=max_scans + 4)  # fmt: skip
            u = env.unwrapped
            indices = range(skip, min(skip + parts, len(u.motors)))
            for i in tqdm(indices, desc=f"{name} {agent}", unit="part"):
                obs, info = env.reset(seed=seed + i, options={"motor_index": i})
                planner.begin_episode(u, seed + i)
                done = False
                while not done and u.scans < max_scans:
                    action = planner.act(obs, info)
                    if action is None:
                        break
                    scans = u.scans
                    obs, _, terminated, truncated, info = env.step(action)
                    done = terminated or truncated
                    if u.scans == scans:
                        continue
                    cloud = u.cloud()
                    f = estimator.features(cloud, u.scans, u.T_object_scans, u.cell)
                    readings = [(f, True)]
                    if f.evidence == "rays":
                        again = blind.features(cloud, u.scans, u.T_object_scans, u.cell)
                        readings.append((again, False))
                    for f, primary in readings:
                        for key, value in (("raw", f.raw_pct), ("spread", f.spread_pct),
                                           ("fit_mm", f.fit_mm), ("size", f.size),
                                           ("standing", f.standing),
                                           ("unexplained", f.unexplained),
                                           ("truth", u.psi),
                                           ("voxels", len(cloud)), ("scan", u.scans),
                                           ("episode", episode),
                                           ("group", name if artefacts == "none"
                                            else f"{name}+{artefacts}"),
                                           ("agent", agent), ("evidence", f.evidence),
                                           ("primary", primary)):  # fmt: skip
                            rows[key].append(value)
                episode += 1
            env.close()
    return {k: np.asarray(v) for k, v in rows.items()}


def merge_samples(paths: Sequence[Path]) -> dict[str, np.ndarray]:
    """The samples of several runs as one (episode ids kept apart)."""
    merged: dict[str, list[np.ndarray]] = {}
    offset = 0
    for path in paths:
        with np.load(path, allow_pickle=False) as run:
            part = {k: run[k] for k in run.files}
        part["episode"] = part["episode"] + offset
        part.setdefault("primary", np.ones(len(part["episode"]), dtype=bool))  # older files
        offset = int(part["episode"].max()) + 1
        for k, v in part.items():
            merged.setdefault(k, []).append(v)
    return {k: np.concatenate(v) for k, v in merged.items()}


def _episodes(samples: dict[str, np.ndarray]):
    for e in np.unique(samples["episode"]):
        at = np.flatnonzero(samples["episode"] == e)
        yield at[np.argsort(samples["scan"][at])]


def tune_fixed_n(samples: dict[str, np.ndarray], goal_pct: float, share: float = 0.98) -> int:
    """The smallest N whose N-th scan is at the goal on >= ``share`` of the episodes."""
    runs = list(_episodes(samples))
    for n in range(1, int(samples["scan"].max()) + 1):
        ok = [len(at) >= n and samples["truth"][at[n - 1]] >= goal_pct for at in runs]
        if np.mean(ok) >= share:
            return n
    return int(samples["scan"].max())


def tune_change_pct(samples: dict[str, np.ndarray], goal_pct: float, target: float = 0.02) -> float:
    """The largest threshold X [%] (stop when a scan added < X % new occupied voxels) whose stops
    are below the goal on <= ``target`` of the episodes."""
    runs = list(_episodes(samples))
    best = 0.0
    for x in np.arange(0.5, 30.0, 0.5):
        premature = 0
        for at in runs:
            voxels, truth = samples["voxels"][at].astype(float), samples["truth"][at]
            added = 100.0 * np.diff(voxels) / np.maximum(voxels[:-1], 1.0)
            stop = np.flatnonzero(added < x)
            if len(stop) and truth[stop[0] + 1] < goal_pct:
                premature += 1
        if premature / max(len(runs), 1) <= target:
            best = float(x)
    return best


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vpp-calibrate-estimate", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    add_version(p)
    p.add_argument("--parts", type=int, default=12, help="training parts per condition")
    p.add_argument("--skip", type=int, default=PARTS_PER_FOLDER,
                   help="training parts left out at the start of each condition (the default "
                   "prior's library: its own parts fit better than any new part)")  # fmt: skip
    p.add_argument("--conditions", default=",".join(DEFAULT_CONDITIONS),
                   help="comma-separated returns-suite conditions")  # fmt: skip
    p.add_argument("--agent", action="append", help=f"planners played (repeatable; default: "
                   f"{', '.join(DEFAULT_AGENTS)})")  # fmt: skip
    p.add_argument("--max-scans", type=int, default=10, help="scans per episode")
    p.add_argument("--artefacts", default="none", choices=["none", "realistic"],
                   help="scanner artefacts of the played episodes")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="reset seed of the first episode")
    p.add_argument("--out", type=Path, required=True, help="the calibration .json")
    p.add_argument("--samples", type=Path, help="also write the per-scan samples (.npz)")
    p.add_argument("--from-samples", type=Path, action="append",
                   help="fit on sample files written by earlier runs instead of playing "
                   "episodes (repeatable: e.g. a clean and an artefacts run)")  # fmt: skip
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    conditions = args.conditions.split(",")
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        parser.error(f"--conditions: unknown {unknown}; use {list(CONDITIONS)}")
    if args.parts < 1 or args.max_scans < 2 or args.skip < 0:
        parser.error("--parts must be >= 1, --skip >= 0 and --max-scans >= 2")
    check_output_file(parser, "--out", args.out, (".json",))
    estimator = CoverageEstimator.default(calibration=Calibration())  # features only
    if args.from_samples:
        try:
            samples = merge_samples(args.from_samples)
        except (OSError, ValueError, KeyError) as exc:
            parser.error(f"--from-samples: {exc}")
    else:
        samples = collect(estimator, args.agent or DEFAULT_AGENTS, conditions, args.parts,
                          args.max_scans, args.seed, {"artefacts": args.artefacts},
                          args.skip)  # fmt: skip
    if args.samples is not None:
        import io

        buffer = io.BytesIO()
        np.savez_compressed(buffer, **samples)
        atomic_write(args.samples, buffer.getvalue())
    goal = estimator.stop.goal_pct
    # the model-free stops are tuned for the planner they are compared with: the default
    default = samples["agent"] == DEFAULT_POLICY
    # each scan once: a second reading of an off-grid scan would read as a scan adding nothing
    chosen = samples["primary"] & (default if default.any() else True)
    tuned = {k: v[chosen] for k, v in samples.items()}
    record = {
        "command": f"vpp-calibrate-estimate {command_args(argv)}",
        "scans": int(samples["primary"].sum()),
        "episodes": len(np.unique(samples["episode"])),
        "conditions": sorted(set(samples["group"].tolist())),
        "agents": sorted(set(samples["agent"].tolist())),
        "tuned_on": DEFAULT_POLICY if default.any() else "all agents",
        "fixed_n": tune_fixed_n(tuned, goal),
        "change_pct": tune_change_pct(tuned, goal),
    }
    calibration = fit_calibration(samples, goal, record=record)
    calibration.save(args.out)
    fits = {e: f"coef {[round(c, 3) for c in f.coef]}, sigma = {f.s0:.2f} + {f.s1:.2f} spread, "
            f"stop_k {f.stop_k}" for e, f in calibration.fits.items()}  # fmt: skip
    print(json.dumps({"fits": fits, "fit_ref_mm": round(calibration.fit_ref_mm, 2)} | record))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
