"""Fixtures of the ROS 2 tests: real rclpy (Fast DDS) on a random domain, on this machine only.

Without the ``ros`` extra the test modules cannot be imported: they are left out and
``test_ros_available.py`` reports the skip; with ``CI`` set (CI installs the extra) they are
collected anyway, so a missing rclpy fails the run.
"""

from __future__ import annotations

import importlib.util
import json
import os
import random
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agents.cell.model import ARM_JOINTS
from vppservice.demo import ROS_JOINT_ORDER, SimulatedStation

# Before any participant exists: a domain of this run, discovery on this machine only.
os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

# CI as tests/conftest.py reads it: set unless empty, "0" or "false".
CI = os.environ.get("CI", "").lower() not in ("", "0", "false")
if importlib.util.find_spec("rclpy") is None and not CI:
    collect_ignore = [p.name for p in Path(__file__).parent.glob("test_*.py")
                      if p.name != "test_ros_available.py"]  # fmt: skip

TABLE_JOINT = "turntable_joint"
TIMEOUT_S = 30.0


@pytest.fixture(scope="session")
def frame(station: SimulatedStation) -> np.ndarray:
    """The scan as the camera's organised frame: (256, 306, 3) [m], NaN where nothing was hit."""
    from vppros.sim.scanner import organised_scan

    return organised_scan(station.newest_scan_camera, station.camera)


@pytest.fixture(scope="session")
def runtime():
    """The service's runtime, as the node and the app build it (one cell: one decision at a
    time)."""
    from vppservice.runtime import Runtime
    from vppservice.settings import ServiceSettings

    return Runtime(ServiceSettings(cells=1))


class CellHarness:
    """A planner node and a cell's side of it (publishers, clients, subscriptions) in one
    namespace, spun by the module's executor."""

    def __init__(self, runtime, context, executor, namespace: str, **config: Any) -> None:
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import JointState, PointCloud2
        from std_msgs.msg import Float64

        from vppros.config import NodeConfig
        from vppros.node import LATCHED, PlannerNode
        from vppros.sim.program import CellProgram, Inbox

        self.planner = PlannerNode(runtime, NodeConfig(**config), namespace=namespace,
                                   context=context)  # fmt: skip
        name = self.planner.get_fully_qualified_name()
        self.program = CellProgram(name, f"{namespace}/camera", f"{namespace}/controller",
                                   TIMEOUT_S, namespace=namespace, context=context)  # fmt: skip
        self.joint_pub = self.program.create_publisher(JointState, "joint_states", 10)
        self.cloud_pub = self.program.create_publisher(PointCloud2, "points", 5)
        self.poses, self.tables = Inbox(), Inbox()
        self.program.create_subscription(PoseStamped, f"{name}/view_pose", self.poses.put, LATCHED)
        self.program.create_subscription(Float64, f"{name}/turntable_target", self.tables.put,
                                         LATCHED)  # fmt: skip
        self.executor = executor
        executor.add_node(self.planner)
        executor.add_node(self.program)
        _wait_for(lambda: self.joint_pub.get_subscription_count() > 0, "joint_states match")
        _wait_for(lambda: self.cloud_pub.get_subscription_count() > 0, "points match")

    def stamp(self):
        return self.program.get_clock().now().to_msg()

    def publish_joints(self, q: np.ndarray, turntable_deg: float) -> None:
        """The arm's and the table's states, named and ordered as UR's driver publishes them."""
        from vppros.messages import joint_state_message

        positions = [q[ARM_JOINTS.index(n)] for n in ROS_JOINT_ORDER] + [np.radians(turntable_deg)]
        names = (*ROS_JOINT_ORDER, TABLE_JOINT)
        self.joint_pub.publish(joint_state_message(names, positions, self.stamp()))

    def publish_scan(self, cloud) -> dict:
        """Publish a cloud; the planner's report on it."""
        reports = self.program.scan_reports.count
        self.cloud_pub.publish(cloud)
        return self.program.scan_reports.after(reports, TIMEOUT_S, "scan report")

    def plan(self) -> tuple[bool, str]:
        response = self.program.call(self.program.plan_client)
        return response.success, response.message

    def condition(self) -> tuple[bool, str]:
        response = self.program.call(self.program.condition_client)
        return response.success, response.message

    def new_part(self) -> dict:
        return json.loads(self.program.call(self.program.new_part_client).message)

    def close(self) -> None:
        for node in (self.program, self.planner):
            self.executor.remove_node(node)
            node.destroy_node()


def _wait_for(condition: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError(f"no {what} within {TIMEOUT_S} s")
        time.sleep(0.01)


@pytest.fixture(scope="module")
def ros() -> Iterator[tuple[Any, Any]]:
    """A context of the module's own and a multi-threaded executor spinning it."""
    import threading

    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    yield context, executor
    executor.shutdown()
    context.try_shutdown()
    spinning.join(timeout=5.0)


@pytest.fixture(scope="module")
def make_cell(ros, runtime) -> Iterator[Callable[..., CellHarness]]:
    """``make_cell(**node_config)``: a planner node and its cell in a namespace of their own."""
    context, executor = ros
    cells: list[CellHarness] = []

    def make(**config: Any) -> CellHarness:
        namespace = f"/t{os.getpid()}_{len(cells)}"
        cells.append(CellHarness(runtime, context, executor, namespace, **config))
        return cells[-1]

    yield make
    for cell in cells:
        cell.close()
