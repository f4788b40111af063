"""``vpp_planner``: the next-view planner as a ROS 2 node, over the service's decision path.

Subscribes ``points`` (``sensor_msgs/PointCloud2``, each message one scan of the part) and
``joint_states``; offers ``~/new_part``, ``~/plan_next_view`` and ``~/condition`` (the part's
condition report from the scans so far, as JSON) (``std_srvs/Trigger``);
publishes ``~/trajectory``, ``~/view_pose``, ``~/turntable_target``, ``~/markers`` and
``~/scan_report`` with transient-local QoS (a late subscriber gets the last one). A scan enters
the session on arrival, placed with the joints at its stamp; ``~/scan_report`` says whether it
was taken and why not. Planning reads the session and the newest joints and decides through
``vppservice.runtime.Runtime.decide``: the planners, checks and answers of ``POST /next-view``.

Nothing a cell sends stops the node: a refused input is a ``success: false`` answer (or a refused
scan) and a warning in the log; a bug is the same with its traceback in the log.
"""

from __future__ import annotations

import json
import traceback
from collections.abc import Callable
from typing import TypeVar

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from agents.planning import Decision, NextViewError, PolicyMismatchError
from agents.scanner import CameraModel
from vppros.answer import decision_json
from vppros.cloud import points_from_cloud
from vppros.config import NodeConfig
from vppros.errors import VppRosError
from vppros.joints import JointHistory, check_limits, stamp_ns
from vppros.markers import view_markers
from vppros.messages import pose_message, trajectory_message, turntable_message
from vppros.session import InspectionSession
from vppservice.cloud_input import CloudReport
from vppservice.errors import ServiceError
from vppservice.runtime import Runtime

__all__ = ["LATCHED", "NODE_NAME", "PlannerNode"]

NODE_NAME = "vpp_planner"
# The last message stays with the publisher for subscribers that join later (RViz, a controller
# restarted mid-inspection).
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
# Reliable, as the Zivid and UR drivers publish (a best-effort reader would lose fragments of a
# frame); a few scans may queue while a decision runs.
_CLOUD_DEPTH = 5
_JOINT_DEPTH = 50
_REFUSED = (VppRosError, NextViewError, ServiceError)
Result = TypeVar("Result")


class PlannerNode(Node):
    """The planner node (see the module docstring for its interface).

    Args:
        runtime: the service's runtime (planners, cells); built once, shared by nothing else.
        config: parameter defaults (the node's ROS parameters override them).
        **node_kwargs: ``rclpy.node.Node``'s (``namespace``, ``context``, ``cli_args``,
            ``parameter_overrides``).

    Raises:
        ValueError: inconsistent frame names or action type.
        UnknownPolicyError, PolicyMismatchError: a named planner the runtime lacks, or an action
            type it does not output.
    """

    def __init__(
        self, runtime: Runtime, config: NodeConfig | None = None, **node_kwargs: object
    ) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        self.config = NodeConfig.declare(self, config)
        self.runtime = runtime
        self._check_planner()
        self.camera = CameraModel.load(runtime.settings.scanner)
        self.joints = JointHistory(self.config.turntable_joint)
        self.session = self._new_session()
        self.joint_sub = self.create_subscription(
            JointState, "joint_states", self._on_joints, _JOINT_DEPTH
        )
        self.create_subscription(PointCloud2, "points", self._on_points, _CLOUD_DEPTH)
        self.turntable_pub = self.create_publisher(Float64, "~/turntable_target", LATCHED)
        self.pose_pub = self.create_publisher(PoseStamped, "~/view_pose", LATCHED)
        self.markers_pub = self.create_publisher(MarkerArray, "~/markers", LATCHED)
        self.trajectory_pub = self.create_publisher(JointTrajectory, "~/trajectory", LATCHED)
        self.scan_report_pub = self.create_publisher(String, "~/scan_report", LATCHED)
        self.create_service(Trigger, "~/new_part", self._on_new_part)
        self.create_service(Trigger, "~/plan_next_view", self._on_plan)
        self.create_service(Trigger, "~/condition", self._on_condition)

    def _check_planner(self) -> None:
        """A named planner must exist and output the named action type (as ``POST /sessions``
        checks); the default one may be missing: planning then answers why."""
        if not self.config.policy:
            return
        planner = self.runtime.policy(self.config.policy)
        if self.config.action_type and self.config.action_type not in planner.action_types:
            raise PolicyMismatchError(
                f"policy {planner.name!r} outputs {list(planner.action_types)} actions, not "
                f"{self.config.action_type!r}"
            )

    def _new_session(self) -> InspectionSession:
        config = self.config
        return InspectionSession(self.runtime, config.policy or None, config.action_type or None)

    def _guarded(self, what: str, work: Callable[[], Result]) -> tuple[Result | None, str]:
        """(``work()``, ""), or (None, the reason) and a log line for a refusal or a bug."""
        try:
            return work(), ""
        except _REFUSED as exc:
            self.get_logger().warning(f"{what} refused: {exc}")
            return None, str(exc)
        except Exception as exc:  # a bug: answered and logged, the node keeps serving
            self.get_logger().error(f"{what} failed:\n{traceback.format_exc()}")
            return None, f"internal error: {type(exc).__name__}: {exc}"

    def _on_joints(self, msg: JointState) -> None:
        try:
            self.joints.update(msg, self.get_clock().now().nanoseconds)
        except VppRosError as exc:
            self.get_logger().warning(f"joint_states ignored: {exc}", throttle_duration_sec=5.0)

    def _take_waiting_joint_states(self) -> None:
        """Read every joint state the subscription holds before using the joints.

        An executor takes one message per subscription and wait, and joint states keep coming
        (50-500 Hz) while a scan is normalised or a decision runs: without this, a scan or a
        plan would read joints some messages behind those published before it.
        """
        while True:
            with self.joint_sub.handle:
                taken = self.joint_sub.handle.take_message(JointState, False)
            if taken is None:
                return
            self._on_joints(taken[0])

    def _add_scan(self, msg: PointCloud2) -> CloudReport:
        self._take_waiting_joint_states()
        points = points_from_cloud(msg)
        frame = self.config.frame_of(msg.header.frame_id)
        taken_at = self.joints.at(stamp_ns(msg.header.stamp))
        return self.session.add_scan(points, frame, taken_at)

    def _on_points(self, msg: PointCloud2) -> None:
        scan = len(self.session.record.history)
        report, reason = self._guarded(f"scan {scan}", lambda: self._add_scan(msg))
        if report is None:
            self.session.refusal = reason
        accepted = report is not None
        out = {"scan": scan if accepted else None, "accepted": accepted, "reason": reason,
               "frame_id": msg.header.frame_id, "scans_done": self.session.scans_done,
               "cloud": report._asdict() if accepted else None}  # fmt: skip
        self.scan_report_pub.publish(String(data=json.dumps(out)))

    def _on_new_part(
        self, request: Trigger.Request, response: Trigger.Response
    ) -> Trigger.Response:
        self.session = self._new_session()
        response.success = True
        response.message = json.dumps({"session_id": self.session.record.session_id})
        self.get_logger().info(f"new part: session {self.session.record.session_id}")
        return response

    def _plan(self) -> str:
        session = self.session
        if session.refusal:
            raise VppRosError(f"the newest scan was refused ({session.refusal}); publish it "
                              "again or start a new part")  # fmt: skip
        self._take_waiting_joint_states()
        current = self.joints.latest()
        check_limits(current.q, *self.runtime.joint_limits)
        decision, estimated = session.decide(current)
        self._publish(decision)
        said = ""
        if estimated is not None:
            estimate, stop = estimated
            said = f", estimate {estimate.value_pct:.1f} %" + (", done" if stop.done else "")
        self.get_logger().info(
            f"view {session.scans_done + 1}: {decision.policy}, table {decision.turntable_deg:.1f} "
            f"deg, path {decision.duration_s:.2f} s, fallback {decision.fallback_used}, "
            f"{decision.timings_ms['total']:.0f} ms{said}"
        )
        return decision_json(decision, session.scans_done, self.config.base_frame, estimated)

    def _on_plan(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        answer, reason = self._guarded("plan_next_view", self._plan)
        response.success, response.message = answer is not None, answer or reason
        return response

    def _on_condition(
        self, request: Trigger.Request, response: Trigger.Response
    ) -> Trigger.Response:
        answer, reason = self._guarded("condition", lambda: json.dumps(self.session.condition()))
        response.success, response.message = answer is not None, answer or reason
        return response

    def _publish(self, decision: Decision) -> None:
        """The decision's messages; the table first: a controller that pairs the table's target
        with the trajectory after it has both when the trajectory arrives."""
        stamp = self.get_clock().now().to_msg()
        base = self.config.base_frame
        self.turntable_pub.publish(turntable_message(decision.turntable_deg))
        self.pose_pub.publish(pose_message(decision.T_base_camera, base, stamp))
        taken = self.session.T_base_cameras
        markers = view_markers(decision.T_base_camera, taken, self.camera, base, stamp)
        self.markers_pub.publish(markers)
        self.trajectory_pub.publish(trajectory_message(decision))
