"""The simulated cell's program: the sequence a real cell's controller runs over ROS 2.

Per view: ask ``plan_next_view``; wait for the controllers' result (they take the trajectory and
the table's target from the planner's topics themselves); trigger the camera's ``capture``; wait
until the planner's ``~/scan_report`` says it took the scan. ``CellProgram`` holds the service
clients and the subscriptions of that sequence; its calls block the calling thread while an
executor spins the nodes on others.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any, NamedTuple

import numpy as np
from rclpy.client import Client
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from vppros.errors import CellCallError
from vppros.messages import trajectory_positions
from vppros.node import LATCHED

__all__ = ["CellProgram", "Inbox", "Planned"]


class Inbox:
    """The newest message of a topic and how many came, for a thread that waits for the next."""

    def __init__(self) -> None:
        self.count = 0
        self.last: Any = None
        self._changed = threading.Condition()

    def put(self, msg: Any) -> None:
        with self._changed:
            self.count += 1
            self.last = msg
            self._changed.notify_all()

    def after(self, count: int, timeout_s: float, what: str) -> Any:
        """The first message after the ``count``-th (CellCallError if none in time)."""
        with self._changed:
            if not self._changed.wait_for(lambda: self.count > count, timeout_s):
                raise CellCallError(f"no {what} within {timeout_s} s")
            return self.last


class Planned(NamedTuple):
    """What one ``plan_next_view`` brought.

    Attributes:
        response: the service's answer.
        result: the controllers' result (None when nothing was planned).
        path: (N, 6) the published trajectory's positions, UR order [rad] (None: nothing
            planned).
        call_ms: the call's round trip [ms].
    """

    response: Trigger.Response
    result: dict[str, Any] | None
    path: np.ndarray | None
    call_ms: float


class CellProgram(Node):
    """The cell program's node.

    Args:
        planner: the planner node's full name (``/vpp_planner``).
        camera: the camera node's full name (``/zivid/zivid_camera``, whose ``capture`` is
            ``/zivid/capture``: the driver's services sit in its namespace).
        controller: the controllers' node's full name.
        timeout_s: how long a call or a message may take [s].
        **node_kwargs: ``rclpy.node.Node``'s (``context``, ...).
    """

    def __init__(
        self, planner: str, camera: str, controller: str, timeout_s: float = 60.0,
        **node_kwargs: object,
    ) -> None:  # fmt: skip
        super().__init__("cell_program", **node_kwargs)
        self.timeout_s = timeout_s
        self.new_part_client = self.create_client(Trigger, f"{planner}/new_part")
        self.plan_client = self.create_client(Trigger, f"{planner}/plan_next_view")
        self.condition_client = self.create_client(Trigger, f"{planner}/condition")
        self.capture_client = self.create_client(Trigger, f"{camera.rpartition('/')[0]}/capture")
        self.scan_reports, self.results, self.trajectories = Inbox(), Inbox(), Inbox()
        self.create_subscription(
            String,
            f"{planner}/scan_report",
            lambda m: self.scan_reports.put(json.loads(m.data)),
            LATCHED,
        )
        self.create_subscription(
            String, f"{controller}/result", lambda m: self.results.put(json.loads(m.data)), 10
        )
        self.create_subscription(JointTrajectory, f"{planner}/trajectory", self.trajectories.put,
                                 LATCHED)  # fmt: skip

    def call(self, client: Client) -> Trigger.Response:
        """Call a Trigger service and wait for its answer."""
        if not client.wait_for_service(timeout_sec=self.timeout_s):
            raise CellCallError(f"service {client.srv_name} did not come up")
        done = threading.Event()
        future = client.call_async(Trigger.Request())
        future.add_done_callback(lambda _: done.set())
        if not done.wait(self.timeout_s):
            raise CellCallError(f"service {client.srv_name} did not answer")
        return future.result()

    def plan(self) -> Planned:
        """Ask for the next view, and wait for the controllers to have executed it."""
        results, trajectories = self.results.count, self.trajectories.count
        t0 = time.perf_counter()
        response = self.call(self.plan_client)
        call_ms = 1e3 * (time.perf_counter() - t0)
        if not response.success:
            return Planned(response, None, None, call_ms)
        trajectory = self.trajectories.after(trajectories, self.timeout_s, "trajectory")
        result = self.results.after(results, self.timeout_s, "controller result")
        return Planned(response, result, trajectory_positions(trajectory), call_ms)

    def capture(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """Trigger the camera; its answer and the planner's report on the scan."""
        reports = self.scan_reports.count
        response = self.call(self.capture_client)
        if not response.success:
            raise CellCallError(f"capture failed: {response.message}")
        return json.loads(response.message), self.scan_reports.after(
            reports, self.timeout_s, "scan report"
        )
