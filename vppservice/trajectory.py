"""A decision's timed joint path as a ROS 2 ``trajectory_msgs/JointTrajectory`` (its fields).

What a FollowJointTrajectory client sends as its goal's ``trajectory``: the joint names, and per
sample the positions, velocities and time from start. The path comes from ``cell.plan`` sampled
every ``planner.sample_dt_s`` (20 ms), starting and ending at rest; the velocities are the
second-order central differences of those samples (``numpy.gradient``), zero at both ends.
The fields are plain JSON values, not models: the answer is validated once, in pydantic's core
(``NextViewResponse.model_validate``); building one ``TrajectoryPoint`` model per sample in
Python took 1.0-1.4 ms of a 2048-point request's ~40 ms, the plain values 0.3 ms.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.cell.model import ARM_JOINTS

__all__ = ["joint_trajectory"]

DECIMALS = 6  # [rad], [rad/s]: a micro-radian is far below the arm's repeatability


def joint_trajectory(
    t: np.ndarray, q_path: np.ndarray, joint_names: list[str] | None = None
) -> dict[str, Any]:
    """The path as ``JointTrajectoryOut`` fields, its joints in ``joint_names`` order.

    Args:
        t: (N,) sample times [s], from 0, increasing.
        q_path: (N, 6) joint positions [rad] in UR's kinematic order (``ARM_JOINTS``).
        joint_names: the order of the output's joints (a permutation of ``ARM_JOINTS``); None:
            UR's order.

    Returns:
        The trajectory (``joint_names``, ``points``).
    """
    names = list(joint_names or ARM_JOINTS)
    columns = [ARM_JOINTS.index(name) for name in names]
    t = np.asarray(t, dtype=np.float64)
    q = np.asarray(q_path, dtype=np.float64)[:, columns]
    qd = np.gradient(q, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    qd[0] = qd[-1] = 0.0  # the planned path starts and ends at rest
    sec, nanosec = np.divmod(np.round(t * 1e9).astype(np.int64), 10**9)
    rows = zip(
        np.round(q, DECIMALS).tolist(), np.round(qd, DECIMALS).tolist(), sec.tolist(),
        nanosec.tolist(), strict=True,
    )  # fmt: skip
    points = [
        {"positions": p, "velocities": v, "time_from_start": {"sec": s, "nanosec": n}}
        for p, v, s, n in rows
    ]
    return {"joint_names": names, "points": points}
