"""What the coverage estimate and the stop rule add to a decision, one core, one thread.

Simulated inspections (generated motors, seeds 3, 5 and 8, binning 8) planned by the default
shape prior through ``agents.planning.decide`` as the service calls it; after each decision the
estimate of the same cloud (``CoverageEstimator.estimate`` + ``done``) is timed apart. With the
shape prior deciding, the hypotheses' fit is shared (the planner fitted the same cloud), so the
estimate costs its own part only; beside a PPO policy it pays the fit too ("cold": the fit's
memos cleared first, the scans' poses computed too, each timed ``--repeat`` times and its
median kept), with "views" evidence when the scans were taken from the prior's candidates (the
unexplained share is computed then) and "cloud" evidence for a policy's off-grid views. Median
and p95 over the decisions after the first, after one warm-up inspection.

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
_OFF_GRID = np.eye(4)
_OFF_GRID[:3, 3] = (5.0, 0.0, 0.0)


def _cold_ms(estimator, cell, cloud, k, poses, views: bool, repeat: int) -> float:
    """A request whose fit nobody shared (a PPO policy decided): the fit, the cloud's grids and
    the scans' poses included; ``views``: the scans' poses matched to the prior's candidates
    (else none is, as for a policy's off-grid views: "cloud" evidence). The median of
    ``repeat`` timings: one decision's time, not the machine's."""
    times = []
    for _ in range(repeat):
        estimator.prior._last_fit = estimator.prior._last_seen = None
        estimator.prior._last_occupancy = None
        t0 = time.perf_counter()
        T_scans = [cell.fk_object(np.asarray(q), t) for q, t in poses]
        if not views:  # moved far off: no candidate matches (each is still looked up)
            T_scans = [_OFF_GRID @ T for T in T_scans]
        estimator.done(estimator.estimate(cloud, k, T_scans, cell))
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def _inspect(cell, planner, estimator, camera, ranges, seed, scans, repeat=1):
    station = SimulatedStation.generated(seed, camera.replace(binning=8))
    poses, rows = [], ([], [], [], [])
    for k in range(scans):
        cloud = station.cloud(2048)
        t0 = time.perf_counter()
        d = decide(cell, planner, cloud, station.q, k, ranges, scan_poses=poses)
        t1 = time.perf_counter()
        T_scans = [cell.fk_object(np.asarray(q), t) for q, t in poses]
        estimator.done(estimator.estimate(cloud, k, T_scans, cell))
        t2 = time.perf_counter()
        if k > 0:
            rows[0].append(1e3 * (t1 - t0))
            rows[1].append(1e3 * (t2 - t1))
            rows[2].append(_cold_ms(estimator, cell, cloud, k, poses, True, repeat))
            rows[3].append(_cold_ms(estimator, cell, cloud, k, poses, False, repeat))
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
    planner = discover_planners(camera)["shape_prior"]
    estimator = CoverageEstimator.default(prior=planner.prior)
    cell = Cell.default()
    _inspect(cell, planner, estimator, camera, ranges, 2, 2)  # warm-up, not counted
    rows = {"decision (decide)": [], "estimate + stop, fit shared": [],
            "estimate + stop, cold, views evidence (fit included)": [],
            "estimate + stop, cold, cloud evidence (a PPO policy's off-grid views)": []}
    for seed in SEEDS:
        for key, values in zip(rows, _inspect(cell, planner, estimator, camera, ranges, seed,
                                              args.scans, args.repeat), strict=True):  # fmt: skip
            rows[key] += values
    print("| stage | median ms | p95 ms | n |\n|---|---|---|---|")
    for key, values in rows.items():
        print(f"| {key} | {np.median(values):.2f} | {np.percentile(values, 95):.2f} | "
              f"{len(values)} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
