"""What the coverage estimate and the stop rule add to a decision, one core, one thread.

Simulated inspections (generated motors, seeds 3, 5 and 8, binning 8) planned through
``agents.planning.decide`` as the service calls it, by the default shape prior and by the PPO
policy ``ppo_dense_3t1r``; after each decision the estimate of the same cloud
(``CoverageEstimator.estimate`` + ``done``) is timed apart. With the shape prior deciding, the
hypotheses' fit is shared (the planner fitted the same cloud), so the estimate costs its own
part only; "cold" clears the fit's memos first (a request nobody fitted), each timed
``--repeat`` times and its median kept. Beside the PPO policy the estimate pays the fit, and its
scans are off the prior's candidates: what each showed of each hypothesis is ray cast on the
hypothesis' mesh (``agents.planning.shape_prior.sight``). In a session the earlier scans' casts
are kept ("session"); "every cast anew" clears them too (the first request a worker sees).
Median and p95 over the decisions after the first, after one warm-up inspection.

    .venv/bin/python bench/estimate_bench.py [--scans 6]

Target (issue 30): estimate + stop <= 3 ms p95 on one core.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.inspection import CoverageEstimator
from agents.planning import decide, discover_planners
from agents.policies.load import pin_torch_threads
from agents.scanner import CameraModel
from vppservice.demo import SimulatedStation

SEEDS = (3, 5, 8)
POLICY = "ppo_dense_3t1r"


def _estimate_ms(estimator, cell, cloud, k, poses, repeat: int, fresh_sight: bool) -> float:
    """The estimate and the stop of one request whose fit nobody shared, the scans' poses
    included; ``fresh_sight``: the ray casts of earlier requests forgotten too. The median of
    ``repeat`` timings: one decision's time, not the machine's."""
    prior = estimator.prior
    times = []
    for _ in range(repeat):
        prior._last_fit = prior._last_seen = prior._last_occupancy = None
        if fresh_sight and prior.sight is not None:
            prior.sight._answers.clear()
        t0 = time.perf_counter()
        T_scans = [cell.fk_object(np.asarray(q), t) for q, t in poses]
        estimator.done(estimator.estimate(cloud, k, T_scans, cell))
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def _inspect(cell, planner, estimator, camera, ranges, seed, scans, repeat=1):
    """Rows of one inspection: (decision, estimate with the decision's fit, estimate cold) for
    the shape prior; (decision, estimate in a session, estimate with every cast anew) beside a
    policy."""
    station = SimulatedStation.generated(seed, camera.replace(binning=8))
    shares_fit = planner is not None and getattr(planner, "prior", None) is estimator.prior
    poses, rows = [], ([], [], [])
    for k in range(scans):
        cloud = station.cloud(2048)
        t0 = time.perf_counter()
        d = decide(cell, planner, cloud, station.q, k, ranges, scan_poses=poses,
                   turntable_deg=station.turntable_deg)  # fmt: skip
        t1 = time.perf_counter()
        if shares_fit:
            T_scans = [cell.fk_object(np.asarray(q), t) for q, t in poses]
            estimator.done(estimator.estimate(cloud, k, T_scans, cell))
            warm = 1e3 * (time.perf_counter() - t1)
        else:  # the session's estimator: earlier scans' casts kept, this cloud's fit not
            warm = _estimate_ms(estimator, cell, cloud, k, poses, 1, False)
        if k > 0:
            rows[0].append(1e3 * (t1 - t0))
            rows[1].append(warm)
            rows[2].append(_estimate_ms(estimator, cell, cloud, k, poses, repeat, not shares_fit))
        poses.append((d.q_target, d.turntable_deg))
        station.scan(d.q_target, d.turntable_deg)
    return rows


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scans", type=int, default=6, help="decisions per inspection")
    p.add_argument("--repeat", type=int, default=5,
                   help="times each cold estimate is timed (its median counts)")
    args = p.parse_args()
    pin_torch_threads(1)
    camera = CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    planners = discover_planners(camera)
    planner, policy = planners["shape_prior"], planners[POLICY]
    estimator = CoverageEstimator.default(prior=planner.prior)
    cell = Cell.default()
    _inspect(cell, planner, estimator, camera, ranges, 2, 2)  # warm-up, not counted
    _inspect(cell, policy, estimator, camera, ranges, 2, 2)
    rows = {"shape prior: decision (decide)": [], "shape prior: estimate + stop, fit shared": [],
            "shape prior: estimate + stop, cold (fit included)": [],
            f"{POLICY}: decision (decide)": [],
            f"{POLICY}: estimate + stop, session (fit, new scan's casts)": [],
            f"{POLICY}: estimate + stop, every cast anew": []}  # fmt: skip
    keys = list(rows)
    for seed in SEEDS:
        for who, offset in ((planner, 0), (policy, 3)):
            found = _inspect(cell, who, estimator, camera, ranges, seed, args.scans, args.repeat)
            for key, values in zip(keys[offset : offset + 3], found, strict=True):
                rows[key] += values
    print("| stage | median ms | p95 ms | n |\n|---|---|---|---|")
    for key, values in rows.items():
        print(f"| {key} | {np.median(values):.2f} | {np.percentile(values, 95):.2f} | "
              f"{len(values)} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
