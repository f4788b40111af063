"""Scanner speed and reachable coverage on a generated motor.

The machine is shared: CPU time per call (time.process_time) is printed beside wall time, and the
minimum beside the median, since other processes inflate both.

Prints: Embree rays per second per core (raw embreex vs trimesh's wrapper, same rays, same run),
the time of one acquisition and one coverage update at 8x8 and 4x4 binning, and the best
reachable coverage of the motor in a clamp-like fixture over a dense view sector.

    .venv/bin/python bench/scanner_bench.py [--seed 0] [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

from agents.scanner import CameraModel, Coverage, RayScene, acquire
from agents.scanner.clamp import ClampConfig, clamp_occluder
from agents.scanner.reachable import SectorGrid, best_reachable_coverage

N_SAMPLES = 16384


def load_motor(seed: int) -> tuple[trimesh.Trimesh, str]:
    """A generated motor in metres (motorgen writes millimetres)."""
    from motorgen import build, sample

    mesh = build(sample(seed=seed)).copy()
    mesh.apply_scale(0.001)
    return mesh, f"motorgen seed {seed}"


def timed(fn, repeats: int) -> tuple[float, float]:
    """(median wall seconds, median CPU seconds) of `fn()` over `repeats` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return float(np.median(wall)), float(np.median(cpu))


def bench_rays(mesh: trimesh.Trimesh, views: list, camera: CameraModel) -> None:
    scene = RayScene(mesh)
    T = views[len(views) // 2].T_object_camera
    rays = camera.replace(binning=2).pixel_rays.reshape(-1, 3) @ T[:3, :3].T
    origins = np.broadcast_to(T[:3, 3], rays.shape)
    on_object = scene.first_hits(T[:3, 3], rays).on_object
    wrapper = trimesh.ray.ray_pyembree.RayMeshIntersector(mesh)
    for label, sel in (("full frame", slice(None)), ("rays that hit the motor", on_object)):
        d = np.ascontiguousarray(rays[sel])
        o = np.ascontiguousarray(origins[sel])
        raw_wall, raw_cpu = timed(lambda d=d: scene.first_hits(T[:3, 3], d), 5)
        wrapper.intersects_first(o, d)  # builds its BVH on the first call
        tm_wall, tm_cpu = timed(lambda o=o, d=d: wrapper.intersects_first(o, d), 3)
        n = len(d)
        print(f"rays: {label}, {n} rays (2x2 binning), {100 * on_object[sel].mean():.0f} % hits")
        print(
            f"  raw embreex      {n / raw_wall / 1e6:6.2f} M rays/s wall,"
            f" {n / raw_cpu / 1e6:6.2f} M per CPU second"
        )
        print(
            f"  trimesh wrapper  {n / tm_wall / 1e6:6.2f} M rays/s wall,"
            f" {n / tm_cpu / 1e6:6.2f} M per CPU second ({tm_cpu / raw_cpu:.1f}x the raw CPU time)"
        )


def bench_step(
    mesh: trimesh.Trimesh, clamp: trimesh.Trimesh, views: list, camera: CameraModel
) -> None:
    for binning, target_ms in ((8, 15.0), (4, 50.0)):
        cam = camera.replace(binning=binning)
        scene = RayScene(mesh, clamp)
        cov = Coverage(mesh, N_SAMPLES, seed=0, occluders=clamp, camera=cam, scene=scene)
        rng = np.random.default_rng(0)
        for view in views:  # warm-up: the allocator settles on the array sizes of this binning
            acquire(scene, view.T_object_camera, cam, rng)
            cov.update(view.T_object_camera)
        cov.reset()
        wall, cpu, points = [], [], []
        for view in views:
            w0, c0 = time.perf_counter(), time.process_time()
            scan = acquire(scene, view.T_object_camera, cam, rng)
            w1, c1 = time.perf_counter(), time.process_time()
            cov.update(view.T_object_camera)
            w2, c2 = time.perf_counter(), time.process_time()
            wall.append((w1 - w0, w2 - w1))
            cpu.append((c1 - c0, c2 - c1))
            points.append(len(scan.points))
        print(
            f"binning {binning}x{binning} ({cam.grid_shape[1]}x{cam.grid_shape[0]} rays max), "
            f"{len(views)} sector views, {N_SAMPLES} samples,"
            f" {np.median(points):.0f} points per scan,"
            f" Psi after all views {cov.percent:.1f} %  (target <= {target_ms:.0f} ms per step)"
        )
        for label, times in (("wall", wall), ("CPU ", cpu)):
            ms = 1e3 * np.array(times)
            step = ms.sum(axis=1)
            print(
                f"  {label} acquire {np.median(ms[:, 0]):6.2f} ms + coverage update"
                f" {np.median(ms[:, 1]):5.2f} ms = {np.median(step):6.2f} ms median,"
                f" {np.percentile(step, 95):6.2f} ms p95, {step.min():6.2f} ms min"
            )
        mask_ms = 1e3 * timed(lambda c=cov, v=views[0]: c.visible_mask(v.T_object_camera), 5)[0]
        print(f"  visible_mask (all samples, no mutation) {mask_ms:5.2f} ms")


def bench_reachable(
    mesh: trimesh.Trimesh, clamp: trimesh.Trimesh, camera: CameraModel, grid: SectorGrid
) -> None:
    plate = ClampConfig().plate_thickness_m
    T0 = trimesh.transformations.translation_matrix((0.0, 0.0, plate))
    target = np.array([0.0, 0.0, plate + 0.5 * mesh.extents[2]])
    views = grid.views(T0, target)
    cam = camera.replace(binning=8)
    for label, occluders in (("with clamp", clamp), ("no clamp, sector only", None)):
        cov = Coverage(mesh, N_SAMPLES, seed=0, occluders=occluders, camera=cam)
        t0 = time.perf_counter()
        result = best_reachable_coverage(cov, views, greedy_steps=30)
        dt = time.perf_counter() - t0
        curve = result.greedy_percent
        to_90 = next((i + 1 for i, p in enumerate(curve) if p >= 0.9 * result.percent), None)
        print(
            f"best reachable coverage {label}: {result.percent:.1f} % of the surface over "
            f"{result.n_views} views ({dt:.1f} s); greedy: 5 views {curve[4]:.1f} %, "
            f"10 views {curve[9]:.1f} %, 30 views {curve[29]:.1f} %; "
            f"90 % of reachable after {to_90} views"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seed", type=int, default=0, help="motorgen seed")
    parser.add_argument("--quick", action="store_true", help="coarser reachable-coverage grid")
    args = parser.parse_args()
    mesh, label = load_motor(args.seed)
    camera = CameraModel.load()
    print(
        f"motor: {label}, {len(mesh.faces)} faces, extents {np.round(mesh.extents, 3).tolist()} m, "
        f"area {mesh.area:.4f} m^2; camera {camera.name}"
    )
    clamp = clamp_occluder(mesh)
    plate = ClampConfig().plate_thickness_m
    T0 = trimesh.transformations.translation_matrix((0.0, 0.0, plate))
    target = np.array([0.0, 0.0, plate + 0.5 * mesh.extents[2]])
    views = SectorGrid(
        phi_deg=(45.0, 135.5, 4), theta_deg=(22.5, 67.5, 3), r_m=(0.6,), table_steps=8
    ).views(T0, target)
    bench_rays(mesh, views, camera)
    bench_step(mesh, clamp, views, camera)
    grid = SectorGrid(table_steps=12) if args.quick else SectorGrid()
    bench_reachable(mesh, clamp, camera, grid)


if __name__ == "__main__":
    main()
