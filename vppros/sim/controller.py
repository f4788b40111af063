"""The simulated cell's controllers as one node: the arm's trajectory controller and the table's.

``cell_controller`` subscribes a ``trajectory_msgs/JointTrajectory`` topic (as a
``JointTrajectoryController``'s ``~/joint_trajectory``) and a ``std_msgs/Float64`` table target
[rad]; once it holds one of each it turns the table, then follows the path, and publishes on
``~/result`` (``std_msgs/String``, JSON ``{"executed": bool, "problem": str}``). Before moving it
checks the motion against the TRUE part, as the HTTP demo's controller does: the path starts at
the current joints, the table turn is free, the path is collision-free at the new table angle.
It publishes ``joint_states`` as UR's broadcaster does (alphabetical joint names) with the
table's joint, on a timer and after every move. Execution is instantaneous: the demo measures
decisions and coverage, not motion.
"""

from __future__ import annotations

import json
import math

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from trajectory_msgs.msg import JointTrajectory

from agents.cell.model import ARM_JOINTS
from vppros.messages import joint_state_message, trajectory_positions
from vppservice.demo import ROS_JOINT_ORDER, SimulatedStation

__all__ = ["ControllerNode", "motion_problem"]

# The trajectory's positions are rounded to a micro-radian (vppservice.trajectory).
_START_TOLERANCE_RAD = 1e-5
# A command is for now, not for whoever subscribes later: no history (volatile).
_COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def motion_problem(station: SimulatedStation, path: np.ndarray, turntable_deg: float) -> str:
    """Why the motion must not be executed on the true part, or "" if it is safe.

    Args:
        station: the station (the current joints and the true part).
        path: (N, 6) joint path in UR's order [rad].
        turntable_deg: the table's target [deg].
    """
    return station.motion_problem(path, turntable_deg, start_atol_rad=_START_TOLERANCE_RAD)


class ControllerNode(Node):
    """The controllers of the simulated station (set it with ``attach``).

    Args:
        trajectory_topic: where the trajectories come from.
        turntable_topic: where the table's targets come from [rad].
        turntable_joint: the table's joint name on ``joint_states``.
        rate_hz: ``joint_states`` rate.
        **node_kwargs: ``rclpy.node.Node``'s (``namespace``, ``context``, ...).
    """

    def __init__(
        self,
        trajectory_topic: str,
        turntable_topic: str,
        turntable_joint: str = "turntable_joint",
        rate_hz: float = 50.0,
        **node_kwargs: object,
    ) -> None:
        super().__init__("cell_controller", **node_kwargs)
        self.turntable_joint = turntable_joint
        self.station: SimulatedStation | None = None
        self._trajectory: JointTrajectory | None = None
        self._table_rad: float | None = None
        self.joint_pub = self.create_publisher(JointState, "joint_states", 10)
        self.result_pub = self.create_publisher(String, "~/result", 10)
        self.create_subscription(Float64, turntable_topic, self._on_table, _COMMAND_QOS)
        self.create_subscription(JointTrajectory, trajectory_topic, self._on_trajectory,
                                 _COMMAND_QOS)  # fmt: skip
        self.create_timer(1.0 / rate_hz, self.publish_state)

    def attach(self, station: SimulatedStation) -> None:
        """Control ``station`` from now on, and say where it stands."""
        self.station = station
        self._trajectory, self._table_rad = None, None
        self.publish_state()

    def publish_state(self) -> None:
        """The station's joints on ``joint_states``, stamped now."""
        if self.station is None:
            return
        q = self.station.q
        positions = [q[ARM_JOINTS.index(name)] for name in ROS_JOINT_ORDER]
        positions.append(math.radians(self.station.turntable_deg))
        stamp = self.get_clock().now().to_msg()
        names = (*ROS_JOINT_ORDER, self.turntable_joint)
        self.joint_pub.publish(joint_state_message(names, positions, stamp))

    def _on_table(self, msg: Float64) -> None:
        self._table_rad = float(msg.data)
        self._execute_when_paired()

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        self._trajectory = msg
        self._execute_when_paired()

    def _execute_when_paired(self) -> None:
        """A decision is one table target and one trajectory, in either order of arrival."""
        if self._trajectory is None or self._table_rad is None or self.station is None:
            return
        trajectory, table_deg = self._trajectory, math.degrees(self._table_rad)
        self._trajectory, self._table_rad = None, None
        path = trajectory_positions(trajectory)
        problem = motion_problem(self.station, path, table_deg)
        if not problem:
            self.station.turntable_deg = table_deg
            self.publish_state()
            self.station.q = path[-1].copy()
            self.publish_state()
        self.result_pub.publish(String(data=json.dumps({"executed": not problem,
                                                        "problem": problem})))  # fmt: skip
