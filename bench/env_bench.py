"""Environment steps per second on one core, planning off (training) and on (evaluation).

Targets (issue 5): >= 50 steps/s with planning off, >= 10 with planning on. Also prints where a
step's time goes (reach, scan, coverage) for a reachable view, to see what to optimise.
Run: ``.venv/bin/python bench/env_bench.py [--steps 300]``.
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from collections.abc import Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from agents.env import InspectEnv, View
from agents.env.observation import encode_cloud
from agents.scanner import DEFAULT_VOXEL_M, VoxelGrid, acquire


def warm_up(env: InspectEnv) -> float:
    """Build every motor's assets (BVH, samples, ceiling) once; returns seconds per motor.

    This one-off cost per motor and process is not part of a step: a training process pays it
    once per motor it meets.
    """
    t0 = time.perf_counter()
    for i in range(len(env.motors)):
        env.reset(seed=0, options={"motor_index": i})
    return (time.perf_counter() - t0) / len(env.motors)


def steps_per_s(env: InspectEnv, n_steps: int, seed: int) -> tuple[float, float]:
    """(steps/s, fraction of reachable picks) over uniform random actions, assets warm."""
    warm_up(env)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    reachable = 0
    t0 = time.perf_counter()
    for _ in range(n_steps):
        _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        reachable += info["reachable"]
        if terminated or truncated:
            env.reset()
    return n_steps / (time.perf_counter() - t0), reachable / n_steps


def stage_times_ms(env: InspectEnv, repeats: int = 50) -> dict[str, float]:
    env.reset(seed=0)
    view = View(90.0, 45.0, 0.6, 30.0)
    T_base_camera = env.T_base_camera(view)
    T_object_camera = env.T_object_camera(view)
    stages = {
        "reach (IK + collision)": lambda: env.cell.reach(T_base_camera, 30.0, env.q),
        "acquire (ray cast)": lambda: acquire(env.assets.scene, T_object_camera, env.camera),
        "coverage update": lambda: (
            env.assets.coverage.reset(),
            env.assets.coverage.update(T_object_camera),
        ),
    }
    return {name: _ms(fn, repeats) for name, fn in stages.items()}


def observation_ms(env: InspectEnv, n_scans: int = 6, repeats: int = 20) -> dict[str, float]:
    """The observation after n_scans scans (60 deg apart): the environment's running voxel grid
    (add the last scan, sample) against re-voxelising the whole cumulative cloud (the baseline)."""
    env.reset(seed=0)
    scans = [
        acquire(env.assets.scene, env.T_object_camera(View(90.0, 45.0, 0.6, 60.0 * k)), env.camera)
        for k in range(n_scans)
    ]
    clouds = [s.points for s in scans]
    grid = VoxelGrid(DEFAULT_VOXEL_M)
    for cloud in clouds[:-1]:
        grid.add(cloud)
    rng = np.random.default_rng(0)
    centre, n = env.assets.p_object_centre, env.config.n_points

    # one untouched copy of the grid per call (warm-up included), made outside the timing
    fresh = [copy.deepcopy(grid) for _ in range(repeats + 1)]

    def incremental() -> None:
        step_grid = fresh.pop().add(clouds[-1])
        encode_cloud(step_grid.centroids(), centre, n, rng, voxel_m=None)

    def whole_cloud() -> None:
        encode_cloud(np.concatenate(clouds), centre, n, rng)

    return {
        f"points after {n_scans} scans": float(sum(len(c) for c in clouds)),
        "observation, running grid": _ms(incremental, repeats),
        "observation, whole cloud": _ms(whole_cloud, repeats),
    }


def _ms(fn: Callable[[], object], repeats: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return 1e3 * (time.perf_counter() - t0) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--motors", default=None)
    args = parser.parse_args()
    kwargs = {"motors": args.motors, "split": "all", "n_points": 256}
    fast = InspectEnv(**kwargs, plan_paths=False)
    print(f"first reset of a motor (assets built once) {warm_up(fast):.2f} s")
    for name, ms in stage_times_ms(fast).items():
        print(f"{name:28s} {ms:8.2f} ms")
    obs = observation_ms(fast)
    print(f"points after 6 scans         {obs.pop('points after 6 scans'):8.0f}")
    for name, ms in obs.items():
        print(f"{name:28s} {ms:8.2f} ms")
    ratio = obs["observation, whole cloud"] / obs["observation, running grid"]
    print(f"observation speed-up         {ratio:8.1f} x")
    rate, frac = steps_per_s(fast, args.steps, seed=1)
    print(f"planning off: {rate:7.1f} steps/s (target >= 50), reachable picks {100 * frac:.0f} %")
    planned = InspectEnv(**kwargs, plan_paths=True)
    rate_p, frac_p = steps_per_s(planned, max(args.steps // 3, 30), seed=1)
    print(
        f"planning on:  {rate_p:7.1f} steps/s (target >= 10), reachable picks {100 * frac_p:.0f} %"
    )
    print(f"ratio off/on: {rate / rate_p:.1f}")


if __name__ == "__main__":
    main()
