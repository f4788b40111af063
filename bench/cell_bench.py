"""Speed and reachability of the inspection cell (agents.cell).

Prints: closed-form IK time (8 branches, and with every 2 pi equivalent), reach() and
is_valid() time, planning time median / p95 over random reachable view poses, and the reachable
fraction of the view sector per r band. The baseline measured in the same run is one pinocchio
forward-kinematics call of the same model.

    .venv/bin/python bench/cell_bench.py [--plans 200] [--samples 3000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from agents.cell import Cell, T_turntable_view, ik_closed_form, stand_in_motor

PHI_DEG, THETA_DEG, R_M = (45.0, 135.5), (22.5, 67.5), (0.35, 1.1)
R_BANDS = ((0.35, 0.6), (0.6, 0.85), (0.85, 1.1))


def _per_call_us(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def _sample_views(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 4): phi [deg], theta [deg], r [m], table angle [deg]."""
    return np.stack(
        [
            rng.uniform(*PHI_DEG, n),
            rng.uniform(*THETA_DEG, n),
            rng.uniform(*R_M, n),
            rng.uniform(0.0, 360.0, n),
        ],
        axis=1,
    )


def _bench_plans(cell: Cell, rng: np.random.Generator, n: int, from_home: bool) -> None:
    """Plan to n random reachable views, from home or from the previous view (an episode)."""
    times, methods, rechecked, failed = [], {}, 0, 0
    q_prev = cell.q_home
    while len(times) < n:
        v = _sample_views(rng, 1)[0]
        deg = v[3] if from_home else 0.0
        start = cell.q_home if from_home else q_prev
        res = cell.reach(cell.T_base_turntable @ T_turntable_view(*v[:3]), deg, start)
        if not res.ok:
            continue
        plan = cell.plan(start, res.q, deg)
        times.append(plan.planning_time_s)
        methods[plan.method or "failed"] = methods.get(plan.method or "failed", 0) + 1
        failed += not plan.ok
        rechecked += plan.ok and cell.check_path(plan.q, deg)
        q_prev = res.q if plan.ok else q_prev
    t_ms = np.array(times) * 1e3
    label = "from home, random table angle" if from_home else "view to view, table at 0 deg"
    print(
        f"plan, {len(times)} reachable views, {label}: p50 {np.median(t_ms):.1f} ms, "
        f"p95 {np.percentile(t_ms, 95):.1f} ms, max {t_ms.max():.1f} ms; methods {methods}; "
        f"failed {failed}; passed the independent re-check {rechecked}"
    )


def _bench_blocked(cell: Cell, rng: np.random.Generator, n: int) -> None:
    """Planning time where the straight joint line collides, so RRTConnect has to run."""
    times, failed = [], 0
    while len(times) < n:
        a, b = _sample_views(rng, 2)
        ra = cell.reach(cell.T_base_turntable @ T_turntable_view(*a[:3]), 0.0, cell.q_home)
        if not ra.ok:
            continue
        rb = cell.reach(cell.T_base_turntable @ T_turntable_view(*b[:3]), 0.0, ra.q)
        if not rb.ok or cell.check_path(np.stack([ra.q, rb.q]), 0.0):
            continue
        plan = cell.plan(ra.q, rb.q, 0.0)
        times.append(plan.planning_time_s)
        failed += not (plan.ok and cell.check_path(plan.q, 0.0))
    t_ms = np.array(times) * 1e3
    print(
        f"plan, {n} pairs with a blocked straight line (RRTConnect): p50 {np.median(t_ms):.1f} ms, "
        f"p95 {np.percentile(t_ms, 95):.1f} ms, max {t_ms.max():.1f} ms; failed {failed}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=200)
    ap.add_argument("--samples", type=int, default=3000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    cell = Cell.default()
    cell.set_object(mesh=stand_in_motor())
    kin_model = cell._kin.model
    data = kin_model.createData()
    q7 = np.zeros(kin_model.nq)
    q7[:6] = cell.q_home
    fk_us = _per_call_us(lambda: pin.forwardKinematics(kin_model, data, q7), 20000)
    poses = [cell.fk_flange(q) for q in rng.uniform(-np.pi, np.pi, (200, 6))]
    it = iter(range(10**9))
    ik_us = _per_call_us(lambda: ik_closed_form(poses[next(it) % 200]), 20000)
    T_cam = [cell.fk(q) for q in rng.uniform(-np.pi, np.pi, (200, 6))]
    ik_all_us = _per_call_us(lambda: cell.ik(T_cam[next(it) % 200]), 5000)
    views = _sample_views(rng, 200)
    T_views = [cell.T_base_turntable @ T_turntable_view(*v[:3]) for v in views]
    reach_us = _per_call_us(
        lambda: cell.reach(T_views[(k := next(it) % 200)], views[k, 3], cell.q_home), 5000
    )
    valid_us = _per_call_us(lambda: cell.is_valid(cell.q_home, 10.0), 10000)
    print(f"baseline pinocchio forwardKinematics : {fk_us:8.2f} us")
    print(f"IK closed form, 8 branches           : {ik_us:8.2f} us  ({ik_us / fk_us:5.1f} x FK)")
    print(
        f"IK, all 2 pi equivalents (256)       : {ik_all_us:8.2f} us  "
        f"({ik_all_us / fk_us:5.1f} x FK)"
    )
    print(
        f"reach (IK + nearest + collision)     : {reach_us:8.2f} us  ({reach_us / fk_us:5.1f} x FK)"
    )
    print(f"is_valid (one collision query)       : {valid_us:8.2f} us")

    _bench_plans(cell, rng, args.plans, from_home=True)
    _bench_plans(cell, rng, args.plans, from_home=False)
    _bench_blocked(cell, rng, 30)

    views = _sample_views(rng, args.samples)
    ok = np.array(
        [
            cell.reach(cell.T_base_turntable @ T_turntable_view(*v[:3]), v[3], cell.q_home).ok
            for v in views
        ]
    )
    print(
        f"reachable fraction of the view sector ({args.samples} samples, stand-in object): "
        f"{ok.mean():.3f}"
    )
    for lo, hi in R_BANDS:
        band = (views[:, 2] >= lo) & (views[:, 2] < hi)
        print(f"  r in [{lo:.2f}, {hi:.2f}) m: {ok[band].mean():.3f}  (n = {band.sum()})")


if __name__ == "__main__":
    main()
