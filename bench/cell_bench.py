"""Speed and reachability of the inspection cell (agents.cell): the mesh model against the
earlier capsule model, side by side in one run.

Prints, for each model: reach() median (IK + nearest branch + collision of the chosen
solution; each input's best of 5 rounds), is_valid() median, planning time median / p95 from
home and view to view, where the straight line is blocked (RRTConnect), the reachable
fraction of the view sector; then the time to fail between configurations on the two sides of
the shoulder-lift wall, with and without the joint walls; and the ratio mesh / capsule of
every figure. Baselines measured in the same run: one pinocchio forward-kinematics call, and
closed-form IK.

    .venv/bin/python bench/cell_bench.py [--plans 100] [--samples 2000]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pinocchio as pin

from agents.cell import Cell, T_turntable_view, ik_closed_form, load_config, stand_in_motor

PHI_DEG, THETA_DEG, R_M = (45.0, 135.5), (22.5, 67.5), (0.35, 1.1)


def _median_us(fn, args: list, rounds: int = 5) -> float:
    """Median over the argument list of each call's best wall time in `rounds` rounds [us].

    The host's speed drifts by 2-3x within minutes on this shared VM (the same FK call took
    0.8 us in one run and 1.9 us in the next); each argument's best of five rounds keeps a
    slow stretch from moving the median, and every figure it is compared with is taken the
    same way in the same run.
    """
    fn(*args[0])
    times = np.empty((rounds, len(args)))
    for r in range(rounds):
        for i, a in enumerate(args):
            t0 = time.perf_counter()
            fn(*a)
            times[r, i] = time.perf_counter() - t0
    return float(np.median(times.min(axis=0)) * 1e6)


def _views(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 4): phi [deg], theta [deg], r [m], table angle [deg]."""
    return np.stack(
        [rng.uniform(*PHI_DEG, n), rng.uniform(*THETA_DEG, n), rng.uniform(*R_M, n),
         rng.uniform(0.0, 360.0, n)], axis=1)  # fmt: skip


def _cell(geometry: str, walls: bool = True) -> Cell:
    cfg = load_config()
    cfg = dataclasses.replace(cfg, robot=dataclasses.replace(cfg.robot, geometry=geometry))
    if not walls:
        cfg = dataclasses.replace(cfg, planner=dataclasses.replace(cfg.planner, joint_walls_deg=()))
    cell = Cell(cfg)
    cell.set_object(mesh=stand_in_motor())
    return cell


def _plans(cell: Cell, views: np.ndarray, from_home: bool) -> dict[str, float]:
    times, clearance, failed, rrt = [], [], 0, 0
    q_prev = cell.q_home
    for v in views:
        deg = v[3] if from_home else 0.0
        start = cell.q_home if from_home else q_prev
        res = cell.reach(cell.T_base_turntable @ T_turntable_view(*v[:3]), deg, start)
        if not res.ok:
            continue
        plan = cell.plan(start, res.q, deg)
        times.append(plan.planning_time_s)
        failed += not plan.ok
        rrt += plan.method == "rrtconnect"
        if plan.ok:
            clearance.append(cell.min_clearance(plan.q, deg))
            q_prev = res.q
    t = np.array(times) * 1e3
    return {"p50_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)),
            "n": len(t), "failed": failed, "rrt": rrt,
            "min_clearance_mm": 1e3 * float(np.min(clearance))}  # fmt: skip


def _blocked(cell: Cell, rng: np.random.Generator, n: int) -> dict[str, float]:
    times, failed = [], 0
    while len(times) < n:
        a, b = _views(rng, 2)
        ra = cell.reach(cell.T_base_turntable @ T_turntable_view(*a[:3]), 0.0, cell.q_home)
        if not ra.ok:
            continue
        rb = cell.reach(cell.T_base_turntable @ T_turntable_view(*b[:3]), 0.0, ra.q)
        if not rb.ok or cell.check_path(np.stack([ra.q, rb.q]), 0.0):
            continue
        plan = cell.plan(ra.q, rb.q, 0.0)
        times.append(plan.planning_time_s)
        failed += not plan.ok
    t = np.array(times) * 1e3
    return {"p50_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)), "failed": failed}


def _measure(geometry: str, args: argparse.Namespace) -> dict[str, float]:
    rng = np.random.default_rng(0)
    cell = _cell(geometry)
    views = _views(rng, 300)
    T_views = [(cell.T_base_turntable @ T_turntable_view(*v[:3]), v[3], cell.q_home) for v in views]
    valid_args = [(cell.q_home, d) for d in views[:, 3]]
    out = {"reach_us": _median_us(cell.reach, T_views),
           "is_valid_us": _median_us(cell.is_valid, valid_args)}  # fmt: skip
    home = _plans(cell, _views(rng, args.plans), from_home=True)
    seq = _plans(cell, _views(rng, args.plans), from_home=False)
    blocked = _blocked(cell, rng, args.blocked)
    out |= {f"plan_home_{k}": v for k, v in home.items()}
    out |= {f"plan_seq_{k}": v for k, v in seq.items()}
    out |= {f"plan_blocked_{k}": v for k, v in blocked.items()}
    samples = _views(rng, args.samples)
    ok = [cell.reach(cell.T_base_turntable @ T_turntable_view(*v[:3]), v[3], cell.q_home).ok
          for v in samples]  # fmt: skip
    out["reachable_fraction"] = float(np.mean(ok))
    return out


def _wall_failure() -> None:
    """Plan between the two sides of the shoulder-lift wall: with walls, without."""
    for walls in (False, True):
        cell = _cell("meshes", walls=walls)
        q_other = cell.q_home.copy()
        q_other[1] += 2.0 * np.pi
        res = cell.plan(cell.q_home, q_other, 0.0)
        print(f"plan across the shoulder-lift wall, walls {'on ' if walls else 'off'}: "
              f"{res.reason} after {1e3 * res.planning_time_s:.1f} ms")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=100)
    ap.add_argument("--blocked", type=int, default=20)
    ap.add_argument("--samples", type=int, default=2000)
    args = ap.parse_args()
    cell = _cell("meshes")
    model, data = cell._kin.model, cell._kin.model.createData()
    q7 = np.zeros(model.nq)
    fk_us = _median_us(lambda: pin.forwardKinematics(model, data, q7), [()] * 1000)
    poses = [(cell.fk_flange(q),) for q in np.random.default_rng(1).uniform(-3, 3, (2000, 6))]
    print(f"baseline pinocchio forwardKinematics median {fk_us:.2f} us; "
          f"IK closed form median {_median_us(ik_closed_form, poses):.2f} us")  # fmt: skip
    before, after = _measure("capsules", args), _measure("meshes", args)
    print(f"{'figure':32s} {'capsules':>12s} {'meshes':>12s} {'ratio':>7s}")
    for key in before:
        b, a = before[key], after[key]
        ratio = f"{a / b:7.2f}" if b else "      -"
        print(f"{key:32s} {b:12.3f} {a:12.3f} {ratio}")
    _wall_failure()


if __name__ == "__main__":
    main()
