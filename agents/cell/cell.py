"""The `Cell` facade: kinematics, IK, collision, planning and timing of the inspection station."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import trimesh

from agents.cell.collision import (
    CollisionChecker,
    WristPairs,
    build_collision,
    fixture_mesh_turntable,
)
from agents.cell.config import DEFAULT_YAML, CellConfig, load_config
from agents.cell.errors import CellInputError
from agents.cell.ik import expand_periodic, ik_closed_form, ik_rows, nearest_first
from agents.cell.joint_ranges import JointWalls
from agents.cell.model import build_kinematics
from agents.cell.object_body import ObjectBody
from agents.cell.planner import JointPlanner
from agents.cell.resolution import motion_bound, motion_radii
from agents.cell.robot_geometry import robot_bodies
from agents.cell.timing import Trajectory, stop_and_go, time_optimal
from agents.common.frames import rot_z


class ReachResult(NamedTuple):
    """Outcome of `Cell.reach`.

    Attributes:
        ok: a collision-free IK solution inside the limits exists.
        q: (6,) the chosen solution [rad] (nearest to q_current), or None.
        reason: "" when ok, else "out_of_reach" (no IK branch), "joint_limits" (no branch
            inside the limits), "joint_wall" (every branch inside the limits lies across a
            joint wall from q_current: no path could reach it) or "collision".
        n_solutions: closed-form solutions found (0..8).
        n_checked: solutions collision-checked, nearest first, until a free one was found.
    """

    ok: bool
    q: np.ndarray | None
    reason: str
    n_solutions: int
    n_checked: int


class PlanResult(NamedTuple):
    """Outcome of `Cell.plan`.

    Attributes:
        ok: a collision-free, timed path was found and re-checked.
        t: (N,) sample times [s], from 0.
        q: (N, 6) joint positions [rad]; q[0] = q_start, q[-1] = q_goal.
        reason: "" when ok, else "start_invalid", "goal_invalid", "joint_wall" (start and
            goal lie on different sides of a joint wall, found before any search) or
            "no_path".
        duration_s: t[-1] [s].
        length_rad: Euclidean joint-space length of the geometric path [rad].
        method: "straight", "rrtconnect", or "" on failure.
        planning_time_s: wall time spent in plan() [s].
        detail: one line saying why it failed ("" when ok).
    """

    ok: bool
    t: np.ndarray
    q: np.ndarray
    reason: str
    duration_s: float
    length_rad: float
    method: str
    planning_time_s: float
    detail: str


def _as_q(q: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (6,) or not np.isfinite(arr).all():
        raise CellInputError(f"{name} must be 6 finite joint angles [rad], got {q!r}")
    return arr


def _as_pose(T: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(T, dtype=float)
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise CellInputError(f"{name} must be a finite 4x4 transform, got shape {arr.shape}")
    return arr


class Cell:
    """The UR10e inspection cell with its turntable, clamp, scanner and (optionally) object.

    Frames: `base` (UR DH base, on the table top), `flange` (tool0), `camera` (optical: z along
    the view, x right, y down), `turntable` (centre of the top face, fixed), `object` (rotates
    with the table angle: T_base_object(deg) = T_base_turntable @ Rz(deg) @ T_turntable_object0).
    Pickles by rebuilding from its config and object body.
    """

    def __init__(self, config: CellConfig, body: ObjectBody | None = None) -> None:
        """Build the models once; mutable per-instance data lives in the checker and planner."""
        self.config = config
        self._kin = build_kinematics(config)
        self._data = self._kin.model.createData()
        self._q7 = np.zeros(self._kin.model.nq)
        self.lower = self._kin.lower
        self.upper = self._kin.upper
        self.velocity_limits = self._kin.velocity
        self.acceleration_limits = np.deg2rad(config.robot.acceleration_deg_s2)
        self.q_home = np.deg2rad(config.robot.home_deg)
        self.T_base_turntable = self._kin.T_base_turntable
        self.T_flange_camera = self._kin.T_flange_camera
        self._T_camera_flange = np.linalg.inv(self._kin.T_flange_camera)
        self._angle_rad = 0.0
        self._robot = robot_bodies(self._kin, config)
        # per body group, (6,) bounds [m] on any point's distance from each joint axis
        self.motion_radii = motion_radii(self._kin.model, self._robot)
        # the dense check's bounds (all bodies, and the wrist's pairs): the same for every object
        self._motion_bound = motion_bound(self.motion_radii, self._robot)
        self._wrist = WristPairs(
            self._kin,
            build_collision(self._kin, config, self._robot, None, self._motion_bound),
            config.planner.wrist_coarse_margin_m,
        )
        self._walls = JointWalls(config.planner.joint_walls_deg, self.lower, self.upper)
        self._planner = JointPlanner(
            self.lower, self.upper, self._free_at_angle, self._path_free_at_angle, config.planner
        )
        self.set_body(body)

    @classmethod
    def default(cls) -> Cell:
        """The station of assets/cell/default.yaml, with an empty clamp."""
        return cls(load_config(DEFAULT_YAML))

    @classmethod
    def from_yaml(cls, path: str | Path) -> Cell:
        """The station described by a cell YAML, with an empty clamp."""
        return cls(load_config(path))

    def __reduce__(self) -> tuple:
        return (Cell, (self.config, self.object_body))

    # -- object ---------------------------------------------------------------------------

    def set_object(
        self,
        mesh: trimesh.Trimesh | None = None,
        points: np.ndarray | None = None,
        T_object_clamp: np.ndarray | None = None,
    ) -> None:
        """Clamp an object: from a mesh (exact BVH) or an observed cloud (inflated hull).

        Args:
            mesh: the object's mesh in the OBJECT frame [m].
            points: (N, 3) observed points in the OBJECT frame [m]; the body is their convex hull
                extended down to z = 0 and inflated by collision.cloud_margin.
                Give neither to empty the clamp; giving both is an error.
            T_object_clamp: with a mesh, the pose of the jaws' frame in the object frame (a part
                clamped turned or slid along the jaws); None: the nominal jaws.
        """
        if mesh is not None and points is not None:
            raise CellInputError("set_object: give mesh or points, not both")
        if mesh is not None:
            self.set_body(ObjectBody.from_mesh(mesh, T_object_clamp))
        elif points is not None:
            self.set_body(ObjectBody.from_points(points, self.config.collision.cloud_margin))
        else:
            self.set_body(None)

    def set_body(self, body: ObjectBody | None) -> None:
        """Clamp an already built object body (None empties the clamp); jaws follow its width."""
        self.object_body = body
        self._last_line: tuple[bytes, bool] | None = None  # _line_free's, of this body
        self._collision = build_collision(
            self._kin, self.config, self._robot, body, self._motion_bound
        )
        self._checker = CollisionChecker(
            self._kin, self._collision, self.config.planner.coarse_margin_m, self._wrist
        )

    def fixture_mesh_object(self) -> trimesh.Trimesh:
        """Turntable top, clamp plate and jaws in the OBJECT frame [m] (they rotate with it)."""
        mesh = fixture_mesh_turntable(self.config, self.object_body)
        mesh.apply_transform(np.linalg.inv(self._kin.T_turntable_object0))
        return mesh

    def T_base_object(self, turntable_deg: float) -> np.ndarray:
        """4x4 pose of the object frame at table angle turntable_deg [deg]."""
        return self.T_base_turntable @ rot_z(turntable_deg) @ self._kin.T_turntable_object0

    # -- kinematics -----------------------------------------------------------------------

    def fk(self, q: np.ndarray) -> np.ndarray:
        """4x4 T_base_camera (optical frame) at arm configuration q [rad]."""
        return self._frame(q, self._kin.camera_frame)

    def fk_object(self, q: np.ndarray, turntable_deg: float) -> np.ndarray:
        """4x4 T_object_camera (optical frame) at arm configuration q [rad] with the table at
        turntable_deg [deg]: where a scan taken there looks from, in the part's frame."""
        return np.linalg.solve(self.T_base_object(turntable_deg), self.fk(q))

    def fk_flange(self, q: np.ndarray) -> np.ndarray:
        """4x4 T_base_flange (tool0) at arm configuration q [rad]."""
        return self._frame(q, self._kin.flange_frame)

    def _frame(self, q: np.ndarray, frame: int) -> np.ndarray:
        self._q7[:6] = q
        pin.forwardKinematics(self._kin.model, self._data, self._q7)
        return pin.updateFramePlacement(self._kin.model, self._data, frame).homogeneous

    def ik(self, T_base_camera: np.ndarray) -> list[np.ndarray]:
        """Every joint solution [rad] placing the camera at T_base_camera, including all 2 pi
        equivalents inside the joint limits (collisions not considered)."""
        T = _as_pose(T_base_camera, "T_base_camera")
        q = ik_closed_form(T @ self._T_camera_flange)
        return list(expand_periodic(q, self.lower, self.upper))

    # -- collision ------------------------------------------------------------------------

    def _free_at_angle(self, q: np.ndarray) -> bool:
        return not self._checker.collides(q, self._angle_rad)

    def _path_free_at_angle(self, q_path: np.ndarray) -> bool:
        if len(q_path) == 2:  # the straight line, perhaps just checked by move_goal
            return self._line_free(q_path[0], q_path[1], self._angle_rad)
        return self._checker.path_is_free(
            q_path, self._angle_rad, self.config.planner.check_slack_m
        )

    def is_valid(self, q: np.ndarray, turntable_deg: float) -> bool:
        """True if q [rad] is inside the limits and collision-free at table angle [deg]."""
        q = _as_q(q, "q")
        if np.any(q < self.lower) or np.any(q > self.upper):
            return False
        return not self._checker.collides(q, np.deg2rad(turntable_deg))

    def colliding_pairs(self, q: np.ndarray, turntable_deg: float) -> list[tuple[str, str]]:
        """Names of the body groups in collision at q [rad], table angle [deg]."""
        return self._checker.colliding_groups(_as_q(q, "q"), np.deg2rad(turntable_deg))

    def geometry_placements(
        self, q: np.ndarray, turntable_deg: float
    ) -> list[tuple[str, object, np.ndarray]]:
        """(group, coal geometry, 4x4 T_base_geometry) of every collision body at q [rad] and
        table angle [deg], for drawing and inspection."""
        return self._checker.placements(_as_q(q, "q"), np.deg2rad(turntable_deg))

    def _as_path(self, q_path: np.ndarray) -> np.ndarray:
        path = np.asarray(q_path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 6 or len(path) == 0:
            raise CellInputError(f"q_path must be an (N >= 1, 6) array, got shape {path.shape}")
        return path

    def check_path(self, q_path: np.ndarray, turntable_deg: float) -> bool:
        """Dense re-check of a joint path: limits, and collision at samples so close that no
        pair can come closer than its margin minus `planner.check_slack_m` between two
        (resolution.py).

        Args:
            q_path: (N, 6) joint positions [rad], checked along the straight segments between.
            turntable_deg: table angle during the motion [deg].
        """
        path = np.asarray(q_path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 6 or len(path) == 0:
            raise CellInputError(f"q_path must be an (N >= 1, 6) array, got shape {path.shape}")
        if np.any(path < self.lower) or np.any(path > self.upper):
            return False
        angle = np.deg2rad(turntable_deg)
        return self._checker.path_is_free(path, angle, self.config.planner.check_slack_m)

    def min_clearance(self, q_path: np.ndarray, turntable_deg: float, stride: int = 5) -> float:
        """The smallest distance [m] between the bodies of any checked pair over the rows of a
        joint path (a mesh object counted by its bounding box: a lower bound near it).

        Distances cost ~3 collision queries each, so every `stride`-th row is measured first
        and then every row around the smallest of those (consecutive 20 ms samples differ by
        millimetres).
        """
        path, angle = np.asarray(q_path, float), np.deg2rad(turntable_deg)
        coarse = sorted({*range(0, len(path), stride), len(path) - 1})
        d = [self._checker.min_distance(path[k], angle) for k in coarse]
        k = coarse[int(np.argmin(d))]
        near = range(max(0, k - stride + 1), min(len(path), k + stride))
        return min(min(d), *(self._checker.min_distance(path[i], angle) for i in near))

    def reach(
        self, T_base_camera: np.ndarray, turntable_deg: float, q_current: np.ndarray
    ) -> ReachResult:
        """The collision-free IK solution nearest to q_current (joint-space distance).

        Args:
            T_base_camera: 4x4 wanted optical-frame pose [m].
            turntable_deg: table angle [deg].
            q_current: (6,) current configuration [rad].
        """
        T = _as_pose(T_base_camera, "T_base_camera")
        q_ref = _as_q(q_current, "q_current")
        sols = ik_rows(T @ self._T_camera_flange)
        if not sols:
            return ReachResult(False, None, "out_of_reach", 0, 0)
        near = nearest_first(sols, q_ref, *self._walls.piece(q_ref))
        if not near:
            inside = nearest_first(sols, q_ref, self.lower, self.upper)
            why = "joint_wall" if inside else "joint_limits"
            return ReachResult(False, None, why, len(sols), 0)
        angle = math.radians(turntable_deg)
        for n, q in enumerate(near, start=1):
            if not self._checker.collides(q, angle):
                return ReachResult(True, np.array(q), "", len(sols), n)
        return ReachResult(False, None, "collision", len(sols), len(near))

    def move_goal(
        self, T_base_camera: np.ndarray, turntable_deg: float, q_current: np.ndarray,
        q_nearest: np.ndarray,
    ) -> np.ndarray:  # fmt: skip
        """The configuration a move to this pose should end in: ``q_nearest`` (``reach``'s
        solution) when the straight joint line to it is free, else the nearest other
        collision-free IK solution whose straight line is, else ``q_nearest`` (``plan`` then
        searches).

        Why: where the nearest solution's line sweeps through the part or the table, another
        branch is usually a straight move away. On 140 decisions of the default planner all 7
        that went to RRTConnect had one (the 2nd or 3rd nearest of 8): 1.8 s of motion instead
        of the search's 4.7-8.2 s detour and its 40-100 ms of planning (docs/results.md,
        "Speed"). The camera pose is the same, so is the scan.

        Args:
            T_base_camera: 4x4 wanted optical-frame pose [m].
            turntable_deg: table angle during the motion [deg].
            q_current: (6,) current configuration [rad].
            q_nearest: (6,) ``reach(T_base_camera, turntable_deg, q_current).q``.
        """
        q_ref = _as_q(q_current, "q_current")
        q_nearest = _as_q(q_nearest, "q_nearest")
        angle = math.radians(turntable_deg)
        if self._line_free(q_ref, q_nearest, angle):
            return q_nearest
        sols = ik_rows(_as_pose(T_base_camera, "T_base_camera") @ self._T_camera_flange)
        for q in nearest_first(sols, q_ref, *self._walls.piece(q_ref)):
            q = np.asarray(q, dtype=np.float64)
            if np.array_equal(q, q_nearest) or self._checker.collides(q, angle):
                continue
            if self._walls.crossed(q_ref, q) is None and self._line_free(q_ref, q, angle):
                return q
        return q_nearest

    def _line_free(self, q_start: np.ndarray, q_goal: np.ndarray, angle_rad: float) -> bool:
        """The dense check of the straight joint line (as ``plan`` tries it first), kept for
        the next call with the same line: ``plan`` checks the line ``move_goal`` chose again."""
        line = np.stack([q_start, q_goal])
        key = line.tobytes() + np.float64(angle_rad).tobytes()
        if self._last_line is not None and self._last_line[0] == key:
            return self._last_line[1]
        free = self._checker.path_is_free(line, angle_rad, self.config.planner.check_slack_m)
        self._last_line = (key, free)
        return free

    # -- planning -------------------------------------------------------------------------

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray, turntable_deg: float) -> PlanResult:
        """Collision-free, timed joint path from q_start to q_goal at a fixed table angle.

        A straight joint line is tried first; otherwise RRTConnect with shortcutting. Every
        geometric path and the sampled trajectory pass the dense re-check before return.

        Args:
            q_start: (6,) start [rad].
            q_goal: (6,) goal [rad].
            turntable_deg: table angle during the motion [deg].
        """
        t0 = time.perf_counter()
        q_start, q_goal = _as_q(q_start, "q_start"), _as_q(q_goal, "q_goal")
        for name, q in (("start_invalid", q_start), ("goal_invalid", q_goal)):
            if not self.is_valid(q, turntable_deg):
                pairs = self.colliding_pairs(q, turntable_deg)
                why = f"in collision: {pairs}" if pairs else "outside the joint limits"
                return self._failure(name, f"{name.split('_')[0]} configuration {why}", t0)
        wall = self._walls.crossed(q_start, q_goal)
        if wall is not None:
            joint, deg = wall
            return self._failure(
                "joint_wall",
                f"joint {joint} would have to pass {deg:.1f} deg, where every configuration "
                "collides (planner.joint_walls_deg): start and goal are not connected",
                t0,
            )
        self._angle_rad = float(np.deg2rad(turntable_deg))
        if np.array_equal(q_start, q_goal):
            traj = Trajectory(np.zeros(1), q_start[None].copy())
            return self._success(traj, 0.0, "straight", t0)
        geo = self._planner.plan(q_start, q_goal)
        if not geo.ok:
            return self._failure(geo.reason, "no collision-free path found within the budget", t0)
        traj = self._timed(geo.waypoints)
        length = float(np.linalg.norm(np.diff(geo.waypoints, axis=0), axis=1).sum())
        return self._success(traj, length, geo.method, t0)

    def _timed(self, waypoints: np.ndarray) -> Trajectory:
        """TOPP-RA along a spline if its samples pass the dense check, else stop-and-go on the
        checked segments themselves."""
        v, a, dt = self.velocity_limits, self.acceleration_limits, self.config.planner.sample_dt_s
        if len(waypoints) > 2:
            traj = time_optimal(waypoints, v, a, dt)
            if self._planner.path_is_free(traj.q):
                return traj
        return stop_and_go(waypoints, v, a, dt)

    @staticmethod
    def _success(traj: Trajectory, length: float, method: str, t0: float) -> PlanResult:
        return PlanResult(True, traj.t, traj.q, "", float(traj.t[-1]), length, method,
                          time.perf_counter() - t0, "")  # fmt: skip

    @staticmethod
    def _failure(reason: str, detail: str, t0: float) -> PlanResult:
        return PlanResult(False, np.empty(0), np.empty((0, 6)), reason, 0.0, 0.0, "",
                          time.perf_counter() - t0, detail)  # fmt: skip
