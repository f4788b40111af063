"""``vpp demo --ros``: the demo's simulated cell as ROS 2 nodes, the planner node between them.

The nodes, on one executor in this process, talk only through ROS 2 topics and services:

- ``/zivid/zivid_camera`` (``ScannerNode``): ``/zivid/capture``, frames on
  ``/zivid/points/xyzrgba`` in ``zivid_optical_frame``, as the Zivid driver;
- ``/cell_controller`` (``ControllerNode``): ``/joint_states``; takes the planner's trajectory
  and table target, checks them against the true part and executes them;
- ``/vpp_planner`` (``vppros.node.PlannerNode``, its ``points`` remapped to the camera's topic);
- ``/cell_program`` (``CellProgram``): per part ``new_part``, then plan, move, capture, until
  the planner says the part is done (its coverage estimate's stop rule) or ``--max-scans``
  scans.

The motors, the arguments, the coverage and the table are the HTTP demo's
(``vppservice.demo``): the same station, the same rows, the same run files and report. Run by
``vpp demo --ros`` as ``python -m vppros.sim.demo demo --ros ...`` (vppros builds on
``vppservice.demo``, so that module starts this one rather than importing it).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

import rclpy
import trimesh
from rclpy.executors import MultiThreadedExecutor

from agents.env.motors import MotorSetError
from agents.planning import NextViewError
from agents.report import ScanRecord
from agents.scanner import CameraModel
from vppros.config import NodeConfig
from vppros.errors import CellCallError
from vppros.node import NODE_NAME, PlannerNode
from vppros.sim.controller import ControllerNode
from vppros.sim.program import CellProgram
from vppros.sim.scanner import ScannerNode
from vppservice.demo import (
    MotorResult,
    ScanRow,
    SimulatedStation,
    build_parser,
    demo_motors,
    done_line,
    print_result,
    record_estimate,
    scan_record,
    write_motor,
)
from vppservice.runtime import Runtime
from vppservice.settings import ServiceSettings

__all__ = ["SimulatedRosCell", "main", "run_motor"]

_CAMERA_NS = "/zivid"
_PLANNER = f"/{NODE_NAME}"


class SimulatedRosCell:
    """The four nodes on a multi-threaded executor (a context manager: it shuts them down).

    Args:
        policy: the planner's name (None: the service's default).
    """

    def __init__(self, policy: str | None) -> None:
        rclpy.init()
        runtime = Runtime(ServiceSettings())
        self.planner = PlannerNode(
            runtime, NodeConfig(policy=policy or ""),
            cli_args=["--ros-args", "-r", f"points:={_CAMERA_NS}/points/xyzrgba"],
        )  # fmt: skip
        self.camera = ScannerNode(namespace=_CAMERA_NS)
        self.controller = ControllerNode(f"{_PLANNER}/trajectory", f"{_PLANNER}/turntable_target")
        self.program = CellProgram(
            _PLANNER, self.camera.get_fully_qualified_name(),
            self.controller.get_fully_qualified_name(),
        )  # fmt: skip
        self.executor = MultiThreadedExecutor(num_threads=4)
        for node in (self.planner, self.camera, self.controller, self.program):
            self.executor.add_node(node)
        self._spinning = threading.Thread(target=self.executor.spin, daemon=True)
        self._spinning.start()

    def __enter__(self) -> SimulatedRosCell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.executor.shutdown()
        for node in (self.program, self.controller, self.camera, self.planner):
            node.destroy_node()
        rclpy.try_shutdown()
        self._spinning.join(timeout=5.0)

    def attach(self, station: SimulatedStation) -> None:
        """Put a new part on the table: the camera and the controllers act on ``station``."""
        self.camera.station = station
        self.controller.attach(station)


def run_motor(
    cell: SimulatedRosCell,
    motor_id: str,
    mesh: trimesh.Trimesh,
    out: Path,
    args: argparse.Namespace,
    ceiling_dir: Path | None = None,
) -> MotorResult:
    """One part's inspection through the nodes; its rows, PNG, run and report."""
    camera = CameraModel.load().replace(binning=args.binning)
    station = SimulatedStation(mesh, camera, args.seed, ceiling_dir)
    cell.attach(station)
    program = cell.program
    program.call(program.new_part_client)
    rows: list[ScanRow] = []
    scans: list[ScanRecord] = []
    stopped, planner = "max scans", args.policy or "the planner node's default policy"
    for scan in range(args.max_scans):
        planned = program.plan()
        if planned.result is None:
            stopped = f"planner refused: {planned.response.message}"
            break
        answer = json.loads(planned.response.message)
        e = answer["coverage_estimate"]
        said = None if e is None else (e["value_pct"], e["low_pct"], e["high_pct"])
        record_estimate(rows, scans, said)  # the answer estimates the scan just taken
        if answer["done"]:
            stopped = done_line(answer["done_reason"], said, station.psi, args.goal,
                                e is None or bool(e["known_shape"]))  # fmt: skip
            break
        if not planned.result["executed"]:
            stopped = f"rejected: {planned.result['problem']}"
            break
        captured, report = program.capture()
        if not report["accepted"]:
            stopped = f"planner refused the scan: {report['reason']}"
            break
        planner = answer["policy"]
        rows.append(
            ScanRow(
                scan=scan + 1,
                coverage_pct=station.psi,
                surface_pct=station.psi_surface,
                new_pct=float(captured["new_pct"]),
                position_m=tuple(answer["camera_pose"]["position"]),
                turntable_deg=station.turntable_deg,
                path_s=float(answer["duration_s"]),
                latency_ms=planned.call_ms,
                server_ms=float(answer["timings_ms"]["total"]),
                fallback=bool(answer["fallback_used"]),
            )
        )
        scans.append(scan_record(rows[-1], station, planned.path))
    return write_motor(station, motor_id, out, rows, scans, stopped, planner, args.goal,
                       f"vpp demo --ros: {motor_id}")  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """The demo over ROS 2; ``argv`` as ``vpp`` takes it (``demo --ros ...``, checked there)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        motors = demo_motors(args)
        print("starting the ROS 2 nodes ...")
        with SimulatedRosCell(args.policy) as cell:
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            print(f"planner ready: {_PLANNER} (ROS_DOMAIN_ID {domain})")
            for i, entry in enumerate(motors.entries[: args.n_motors]):
                result = run_motor(
                    cell, entry.motor_id, motors.mesh(i), args.out, args, motors.ceiling_dir
                )
                print_result(result)
    except (MotorSetError, CellCallError, NextViewError) as exc:
        parser.exit(2, f"vpp demo --ros: error: {exc}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
