"""``vpp demo``: the cell controller played against the simulated cell, through the real service.

A few motors are generated with motorgen (or read from ``--motors DIR``), the service is started
as a child process on a free local port, and for each motor the controller, a client of the
service (``vppservice.client.VppClient``), runs an inspection session:

1. start a session; send the newest scan only (none before the first one), in the camera frame
   as the scanner gives it, with the joints named and in the order of ROS 2 ``/joint_states``,
2. re-check the returned path against the TRUE mesh (``cell.check_path``) and the table turn,
3. follow it, turn the table, acquire with the simulated scanner, update the coverage,

until ``--goal`` percent coverage or ``--max-scans`` scans, then end the session. It prints a table
per motor and writes per motor a PNG of the final coverage and the views, the run
(``<motor>.run.json`` and the coloured ``<motor>.ply``, `agents.report`) and its offline HTML
report. The service is always shut down.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import trimesh

from agents.cell import Cell
from agents.cell.model import ARM_JOINTS
from agents.common.assets import asset_path
from agents.common.cli_checks import add_version, check_output_dir
from agents.env.default_motors import default_motor_dir
from agents.env.motor_assets import MotorAssets
from agents.env.motors import MM_TO_M, MotorSet, MotorSetError
from agents.report import ScanRecord, build_report, find_runs, write_run
from agents.report.cli import add_parser as add_report_parser
from agents.report.cli import run as run_report
from agents.report.run import camera_path
from agents.scanner import CameraModel, acquire, fixed_size
from agents.scanner.render import render_coverage
from vppservice.auth import environment_token
from vppservice.cli import prepare_caches
from vppservice.client import ServiceCallError, VppClient
from vppservice.schemas import NextViewResponse
from vppservice.server import ServiceProcess, ServiceStartError

__all__ = ["ScanRow", "SimulatedStation", "build_parser", "main", "run_motor"]

N_SAMPLES = 10_000  # coverage samples per part, as in the environment
# The order UR's ROS 2 driver publishes /joint_states in (alphabetical, not kinematic): the demo
# sends its joints this way, named, as a ROS controller would.
ROS_JOINT_ORDER = ("elbow_joint", "shoulder_lift_joint", "shoulder_pan_joint",
                   "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")  # fmt: skip


class ScanRow(NamedTuple):
    """One line of the per-scan table."""

    scan: int
    coverage_pct: float  # against the coverable ceiling: the goal's basis
    surface_pct: float  # against the whole surface
    new_pct: float
    position_m: tuple[float, float, float]
    turntable_deg: float
    path_s: float
    latency_ms: float
    server_ms: float
    fallback: bool
    # the service's estimate of this scan's coverage and its 90 % interval (the next answer's)
    estimate: tuple[float, float, float] | None = None


class MotorResult(NamedTuple):
    """A motor's run: its rows, whether it ended on a refusal, the PNG, the HTML report and the
    condition report's line ("" without one)."""

    motor_id: str
    rows: list[ScanRow]
    stopped: str
    png: Path
    report: Path
    condition: str = ""


class SimulatedStation:
    """The simulated station: the true part, the scanner, and what has been measured.

    The part's scene, coverage and coverable ceiling are the environment's own
    (``agents.env.MotorAssets``), so the demo measures coverage exactly as training and
    evaluation do: ``psi`` against the coverable ceiling, ``psi_surface`` against the whole part.

    Args:
        mesh: the true part in the object frame [m].
        camera: the scanner model.
        seed: seed of the depth noise, the coverage samples and the cloud downsampling.
        ceiling_dir: cache folder of the coverable ceiling (None: compute it here).
    """

    def __init__(
        self, mesh: trimesh.Trimesh, camera: CameraModel, seed: int, ceiling_dir: Path | None = None
    ) -> None:
        self.cell = Cell.default()
        self.camera = camera
        self.part = MotorAssets(mesh, self.cell, camera, N_SAMPLES, seed, ceiling_dir)
        self.occluders = self.cell.fixture_mesh_object()
        self.scene = self.part.scene
        self.coverage = self.part.coverage
        self.rng = np.random.default_rng(seed)
        self.q = np.asarray(self.cell.q_home, dtype=float)
        self.turntable_deg = 0.0
        self.clouds: list[np.ndarray] = []
        self.T_object_cameras: list[np.ndarray] = []
        self.newest_scan_camera = np.zeros((0, 3), dtype=np.float32)

    @property
    def psi(self) -> float:
        """Coverage against the part's coverable ceiling [%] (the goal's basis)."""
        return self.part.psi("coverable")

    @property
    def psi_surface(self) -> float:
        """Coverage against the part's whole surface [%]."""
        return self.part.psi("surface")

    @classmethod
    def generated(cls, motor_seed: int, camera: CameraModel, seed: int = 0) -> SimulatedStation:
        """A station holding the motorgen motor of ``motor_seed`` (scaled to metres)."""
        import motorgen

        mesh = motorgen.build(motorgen.sample(seed=motor_seed))
        mesh.apply_scale(MM_TO_M)
        return cls(mesh, camera, seed)

    def cloud(self, n_points: int) -> np.ndarray:
        """The cumulative measured cloud (object frame [m]), downsampled to at most n_points."""
        if not self.clouds:
            return np.zeros((0, 3))
        cloud = np.concatenate(self.clouds)
        return fixed_size(cloud, n_points, self.rng) if len(cloud) > n_points else cloud

    def check(self, answer: NextViewResponse) -> str:
        """Why the returned motion must not be executed, or "" if it is safe on the true part."""
        path = np.asarray(answer.joint_path.q, dtype=float)
        return self.motion_problem(path, float(answer.turntable_deg), start_atol_rad=1e-9)

    def motion_problem(self, path: np.ndarray, turntable_deg: float, start_atol_rad: float) -> str:
        """Why a joint path (N, 6) [rad] and a table target [deg] must not be executed on the true
        part, or "" if they are safe: the path must start where the arm stands (within
        ``start_atol_rad``), and neither the table turn nor the path may collide with the part."""
        if not np.allclose(path[0], self.q, atol=start_atol_rad):
            return "path does not start at the current joints"
        if not self.cell.is_valid(self.q, turntable_deg):
            return "the table turn collides with the true part"
        if not self.cell.check_path(path, turntable_deg):
            return "path collides with the true part"
        return ""

    def follow_and_scan(self, answer: NextViewResponse) -> float:
        """Move along the path, turn the table, acquire; returns the newly covered percent."""
        return self.scan(answer.joint_path.q[-1], float(answer.turntable_deg))

    def scan(self, q: np.ndarray, turntable_deg: float) -> float:
        """Acquire with the arm at q [rad], the table at turntable_deg [deg]; new coverage [%]
        (coverable basis)."""
        self.q = np.asarray(q, dtype=float)
        self.turntable_deg = float(turntable_deg)
        T_object_camera = self.cell.fk_object(self.q, self.turntable_deg)
        scan = acquire(self.scene, T_object_camera, camera=self.camera, rng=self.rng)
        if len(scan.points):
            self.clouds.append(np.asarray(scan.points, dtype=np.float32))
        # What the scanner itself reports: the points in its optical frame.
        R, t = T_object_camera[:3, :3], T_object_camera[:3, 3]
        self.newest_scan_camera = ((scan.points - t) @ R).astype(np.float32)
        self.T_object_cameras.append(T_object_camera)
        psi_before = self.psi
        self.coverage.update(T_object_camera)
        return self.psi - psi_before


def run_motor(
    client: VppClient,
    motor_id: str,
    mesh: trimesh.Trimesh,
    out: Path,
    args: argparse.Namespace,
    ceiling_dir: Path | None = None,
) -> MotorResult:
    """One inspection session on one motor; returns its table rows and writes its PNG."""
    camera = CameraModel.load().replace(binning=args.binning)
    station = SimulatedStation(mesh, camera, args.seed, ceiling_dir)
    rows: list[ScanRow] = []
    scans: list[ScanRecord] = []
    stopped = "max scans"
    planner = args.policy or "the service's default policy"
    session = client.start_session(policy=args.policy, part_id=motor_id)
    for scan in range(args.max_scans):
        joints = [float(station.q[ARM_JOINTS.index(name)]) for name in ROS_JOINT_ORDER]
        t0 = time.perf_counter()
        try:
            answer = client.add_scan(
                session.session_id, station.newest_scan_camera, joints, station.turntable_deg,
                frame="camera", joint_names=ROS_JOINT_ORDER,
            )  # fmt: skip
        except ServiceCallError as exc:
            stopped = f"service refused ({exc.status_code}): {exc.detail}"
            break
        latency_ms = 1e3 * (time.perf_counter() - t0)
        e = answer.coverage_estimate
        said = None if e is None else (e.value_pct, e.low_pct, e.high_pct)
        record_estimate(rows, scans, said)  # the answer estimates the scan just sent
        if answer.done:
            stopped = done_line(answer.done_reason, said, station.psi, args.goal,
                                e is None or e.known_shape)  # fmt: skip
            break
        problem = station.check(answer)
        if problem:
            stopped = f"rejected: {problem}"
            break
        new_pct = station.follow_and_scan(answer)
        planner = answer.policy
        rows.append(
            ScanRow(
                scan=scan + 1,
                coverage_pct=station.psi,
                surface_pct=station.psi_surface,
                new_pct=new_pct,
                position_m=tuple(answer.camera_pose.position),
                turntable_deg=station.turntable_deg,
                path_s=float(answer.duration_s),
                latency_ms=latency_ms,
                server_ms=float(answer.timings_ms["total"]),
                fallback=bool(answer.fallback_used),
            )
        )
        scans.append(scan_record(rows[-1], station, answer.joint_path.q))
    report = None
    if scans:  # what the scans say of the part's condition
        try:
            report = client.condition(session.session_id).model_dump(mode="json")
        except ServiceCallError as exc:
            stopped += f"; no condition report ({exc.status_code}): {exc.detail}"
    client.end_session(session.session_id)
    return write_motor(station, motor_id, out, rows, scans, stopped, planner, args.goal,
                       f"vpp demo: {motor_id}", report)  # fmt: skip


def record_estimate(
    rows: list[ScanRow], scans: list[ScanRecord], said: tuple[float, float, float] | None
) -> None:
    """Put the planner's estimate (value, low, high) on the last scan's row and record: an
    answer estimates the scan sent with it, so the estimate arrives one answer late."""
    if rows and said is not None:
        rows[-1] = rows[-1]._replace(estimate=said)
        scans[-1] = dataclasses.replace(scans[-1], estimate=said)


def done_line(
    reason: str | None, said: tuple[float, float, float] | None, true_pct: float, goal_pct: float,
    known_shape: bool = True,
) -> str:  # fmt: skip
    """Why the planner said done, its estimate (value, low, high) beside the simulator's truth,
    a loud mark when it stopped below the goal, and a note when the part does not look like the
    library's (its estimate is then unsure and its interval wide)."""
    estimate = "" if said is None else ": estimate {:.1f} % [{:.1f}, {:.1f}]".format(*said)
    line = f"done ({reason}){estimate}, true {true_pct:.1f} %"
    if reason == "estimate" and true_pct < goal_pct:
        line += f" -- PREMATURE STOP: the true coverage is below the goal {goal_pct:g} %"
    if not known_shape:
        line += ("; the part does not look like the prior's library (known_shape false): a "
                 "prior of its own family plans and estimates it better (vpp-build-prior)")
    return line


def write_motor(
    station: SimulatedStation, motor_id: str, out: Path, rows: list[ScanRow],
    scans: list[ScanRecord], stopped: str, planner: str, goal_pct: float, title: str,
    condition_report: dict | None = None,
) -> MotorResult:  # fmt: skip
    """A finished part's PNG, run file and HTML report (both demos write them alike), with the
    condition report where the service gave one."""
    png = render_coverage(
        station.coverage, station.part.coverable, station.T_object_cameras,
        out / f"{motor_id}.png", occluders=station.occluders, title=title,
    )  # fmt: skip
    run_file = write_run(
        out, station.coverage, station.part.coverable, tuple(scans),
        motor_id=motor_id, planner=planner, stopped=stopped, goal_pct=goal_pct,
        condition_report=condition_report,
    )  # fmt: skip
    report = build_report(find_runs(run_file), out / f"{motor_id}.html", title)
    return MotorResult(motor_id, rows, stopped, png, report, condition_line(condition_report))


def condition_line(report: dict | None) -> str:
    """The condition report in one line: the tags said and the components not seen."""
    if report is None:
        return ""
    unseen = [c["component"] for c in report["components"] if c["state"] == "unseen"]
    tags = ", ".join(report["tags"]) or "nothing missing, broken or attached"
    return f"condition: {tags}" + (f" (not seen: {', '.join(unseen)})" if unseen else "")


def scan_record(row: ScanRow, station: SimulatedStation, q_path: object) -> ScanRecord:
    """The run's record of the scan just made (decision time: the planner's own)."""
    return ScanRecord(
        scan=row.scan, coverage_pct=row.coverage_pct, surface_pct=row.surface_pct,
        new_pct=row.new_pct, turntable_deg=row.turntable_deg, path_s=row.path_s,
        decision_ms=row.server_ms, fallback=row.fallback,
        T_object_camera=tuple(map(tuple, station.T_object_cameras[-1].tolist())),
        camera_path_m=camera_path(station.cell, np.asarray(q_path), row.turntable_deg),
    )  # fmt: skip


_HEADER = ("scan", "cov %", "est % [90 %]", "surface %", "new %", "camera x, y, z [m] (base)",
           "table deg", "path s", "latency ms", "server ms", "fallback")  # fmt: skip


def print_result(result: MotorResult) -> None:
    """A motor's outcome as both demos print it: why it stopped, its table, its files."""
    print(f"\n{result.motor_id}: {result.stopped}")
    print(format_rows(result.rows))
    if result.condition:
        print(result.condition)
    print(f"picture: {result.png}\nreport: {result.report}")


def format_rows(rows: list[ScanRow]) -> str:
    """The per-scan table as aligned plain text."""
    cells = [_HEADER] + [
        (
            str(r.scan),
            f"{r.coverage_pct:.1f}",
            "-" if r.estimate is None else "{:.1f} [{:.1f}, {:.1f}]".format(*r.estimate),
            f"{r.surface_pct:.1f}",
            f"{r.new_pct:.1f}",
            ", ".join(f"{v:+.3f}" for v in r.position_m),
            f"{r.turntable_deg:.1f}",
            f"{r.path_s:.2f}",
            f"{r.latency_ms:.1f}",
            f"{r.server_ms:.1f}",
            "yes" if r.fallback else "no",
        )
        for r in rows
    ]
    widths = [max(len(row[i]) for row in cells) for i in range(len(_HEADER))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vpp", description="motorvpp: the end-to-end demo")
    add_version(p)
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="play the cell controller against the simulated cell")
    d.add_argument("--motors", type=Path, help="a motorgen directory (default: the built-in set)")
    d.add_argument("--n-motors", type=int, default=2, help="motors to run (default 2)")
    d.add_argument("--out", type=Path, default=Path("out/demo"), help="PNG folder (out/demo)")
    d.add_argument("--policy", help="decision policy (default: the service's default)")
    d.add_argument("--goal", type=float, default=90.0, help="coverage goal [%%] (default 90)")
    d.add_argument("--max-scans", type=int, default=10, help="scans per motor (default 10)")
    d.add_argument("--binning", type=int, default=8, help="scanner pixel binning (default 8)")
    d.add_argument("--seed", type=int, default=0, help="seed of noise and downsampling")
    d.add_argument("--ros", action="store_true",
                   help="the cell as ROS 2 nodes around the planner node, not through the HTTP "
                        "service (needs motorvpp[ros]; docs/ros2.md)")  # fmt: skip
    add_report_parser(sub)
    return p


def _check_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    for name, low in (("n_motors", 1), ("max_scans", 1), ("binning", 1)):
        if getattr(args, name) < low:
            parser.error(f"--{name.replace('_', '-')} = {getattr(args, name)} must be >= {low}")
    if not 0.0 < args.goal <= 100.0:
        parser.error(f"--goal = {args.goal} must be in (0, 100]")
    if args.motors is not None and not args.motors.is_dir():
        parser.error(f"--motors {args.motors} is not a directory")


def demo_motors(args: argparse.Namespace) -> MotorSet:
    """The motors to run: held-out motors of ``--motors`` or of the built-in set."""
    directory = args.motors
    if directory is None:
        print("motors: the built-in set (generated once with motorgen into the cache)")
        directory = default_motor_dir()
    return MotorSet(directory, split="heldout")


def _run_ros(parser: argparse.ArgumentParser, argv: Sequence[str]) -> int:
    """The demo over ROS 2 (``vppros.sim.demo``), in a process of its own: vppros builds on this
    module, so this module starts it instead of importing it."""
    if importlib.util.find_spec("rclpy") is None:
        parser.error("--ros needs the ROS 2 extra: pip install 'motorvpp[ros]'")
    return subprocess.run([sys.executable, "-m", "vppros.sim.demo", *argv], check=False).returncode


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "report":
        return run_report(args, parser)
    _check_args(args, parser)
    check_output_dir(parser, "--out", args.out)
    if args.ros:
        return _run_ros(parser, sys.argv[1:] if argv is None else argv)
    service_args = ["--policy", args.policy] if args.policy else []
    try:
        motors = demo_motors(args)
        prepare_caches(asset_path("policies"))  # before the service: it then starts fast
        print("starting the service ...")
        with ServiceProcess(service_args, log_path=args.out / "service.log") as service:
            print(f"service ready at {service.url}")
            # The service inherits this environment: the token it requires, if any, is here.
            with VppClient(service.url, token=environment_token(service.env)) as client:
                for i, entry in enumerate(motors.entries[: args.n_motors]):
                    result = run_motor(
                        client, entry.motor_id, motors.mesh(i), args.out, args, motors.ceiling_dir
                    )
                    print_result(result)
    except (MotorSetError, ServiceStartError, ServiceCallError) as exc:
        parser.exit(2, f"vpp demo: error: {exc}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
