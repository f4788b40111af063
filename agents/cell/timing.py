"""Time parametrisation of a joint path under velocity and acceleration limits (toppra).

toppra is imported at the first time-optimal trajectory, not with the cell: toppra 0.6 imports
matplotlib.pyplot at its own import (~0.5 s of a service worker's ~2 s of imports on 2 cores),
and a worker starting to replace a killed one serves sooner without it. A worker imports it in
the background once it serves (``warm_up``), so that its first timed path does not pay it.
"""

from __future__ import annotations

import functools
import itertools
from types import ModuleType
from typing import NamedTuple

import numpy as np


class Trajectory(NamedTuple):
    """Timed joint trajectory: times t (N,) [s] and positions q (N, 6) [rad]."""

    t: np.ndarray
    q: np.ndarray


@functools.cache
def _toppra() -> ModuleType:
    import toppra  # here: see the module docstring
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    return toppra


def warm_up() -> None:
    """Import toppra now (a service worker's background thread, once the worker serves)."""
    _toppra()


def _path_parameter(waypoints: np.ndarray) -> np.ndarray:
    """Cumulative joint-space arc length, normalised to [0, 1]."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    return s / s[-1]


def time_optimal(
    waypoints: np.ndarray, v_max: np.ndarray, a_max: np.ndarray, dt: float
) -> Trajectory:
    """Time-optimal trajectory along a cubic spline through the waypoints (TOPP-RA).

    Args:
        waypoints: (K, 6) joint waypoints [rad], K >= 2, not all equal.
        v_max: (6,) joint speed limits [rad/s].
        a_max: (6,) joint acceleration limits [rad/s^2].
        dt: output sampling period [s]; the final sample is the goal.

    Returns:
        The timed trajectory, starting and ending at rest at the first and last waypoint.
    """
    ta = _toppra()
    path = ta.SplineInterpolator(_path_parameter(waypoints), waypoints, bc_type="clamped")
    cons = [
        ta.constraint.JointVelocityConstraint(np.stack([-v_max, v_max], axis=1)),
        ta.constraint.JointAccelerationConstraint(np.stack([-a_max, a_max], axis=1)),
    ]
    gridpoints = np.linspace(0.0, 1.0, 20 * len(waypoints) + 20)
    instance = ta.algorithm.TOPPRA(
        cons, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel"
    )
    traj = instance.compute_trajectory(0.0, 0.0)
    if traj is None:
        return stop_and_go(waypoints, v_max, a_max, dt)
    duration = float(traj.duration)
    t = np.append(np.arange(0.0, duration, dt), duration)
    q = traj(t)
    q[0], q[-1] = waypoints[0], waypoints[-1]
    return Trajectory(t, q)


def stop_and_go(
    waypoints: np.ndarray, v_max: np.ndarray, a_max: np.ndarray, dt: float
) -> Trajectory:
    """Trapezoidal speed profile on each straight segment, at rest at every waypoint.

    The samples lie exactly on the segments, so a path that passed the dense check stays valid.

    Args:
        waypoints: (K, 6) joint waypoints [rad].
        v_max: (6,) joint speed limits [rad/s].
        a_max: (6,) joint acceleration limits [rad/s^2].
        dt: output sampling period [s].

    Returns:
        The timed trajectory.
    """
    ts, qs, t0 = [np.zeros(1)], [waypoints[:1]], 0.0
    for q0, q1 in itertools.pairwise(waypoints):
        dq = q1 - q0
        moving = np.abs(dq) > 0.0
        if not moving.any():
            continue
        # Largest path speed and acceleration (per unit of the segment parameter u in [0, 1]).
        v = float(np.min(v_max[moving] / np.abs(dq[moving])))
        a = float(np.min(a_max[moving] / np.abs(dq[moving])))
        t_acc = min(v / a, np.sqrt(1.0 / a))
        v_peak = a * t_acc
        t_cruise = (1.0 - a * t_acc**2) / v_peak
        total = 2.0 * t_acc + t_cruise
        tt = np.append(np.arange(dt, total, dt), total)
        u = np.where(
            tt < t_acc,
            0.5 * a * tt**2,
            np.where(
                tt < t_acc + t_cruise,
                0.5 * a * t_acc**2 + v_peak * (tt - t_acc),
                1.0 - 0.5 * a * (total - tt) ** 2,
            ),
        )
        ts.append(t0 + tt)
        qs.append(q0 + np.outer(np.clip(u, 0.0, 1.0), dq))
        t0 += total
    return Trajectory(np.concatenate(ts), np.concatenate(qs))
