"""The HTTP contract of the service: request and response records (pydantic v2).

Field names are the cell controller's integration contract; keep them.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, Strict, field_validator

from agents.cell.model import ARM_JOINTS
from vppservice.cloud_input import COORDINATE_LIMIT_M, UNITS_M
from vppservice.settings import MAX_POINTS

__all__ = [
    "CameraPose",
    "CloudOut",
    "ErrorResponse",
    "FieldError",
    "HealthResponse",
    "JointPath",
    "JointTrajectoryOut",
    "LivenessResponse",
    "NextViewRequest",
    "NextViewResponse",
    "NoViewDetail",
    "PolicyInfo",
    "ScanPose",
    "ScanRequest",
    "ScanResponse",
    "SessionCreate",
    "SessionOut",
    "StationState",
    "ViewOut",
]



def _not_a_boolean(value: Any) -> Any:
    # pydantic's lax mode reads true as 1.0: a joint of 1 rad nobody sent.
    if isinstance(value, bool):
        raise ValueError("must be a number, not a boolean")
    return value


NotBool = BeforeValidator(_not_a_boolean)
Finite = Annotated[float, NotBool, Field(allow_inf_nan=False)]
# No point of the station lies farther than COORDINATE_LIMIT_M from the object's origin; larger
# values are typing errors (millimetres sent as metres) and would only degrade the collision body.
# The bound in the smallest accepted unit (mm); the metric bound is checked after scaling
# (vppservice.cloud_input), where the offending point's index is named too.
POINT_LIMIT_ANY_UNIT = COORDINATE_LIMIT_M / min(UNITS_M.values())
# Strict: a JSON number only (no boolean, no numeric string), checked by pydantic's core without
# a Python call per coordinate (a 2048-point body: 18.6 -> 2.8 ms, the lax float with NotBool).
Coordinate = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-POINT_LIMIT_ANY_UNIT, le=POINT_LIMIT_ANY_UNIT)
]
Point = tuple[Coordinate, Coordinate, Coordinate]
Joints = Annotated[list[Finite], Field(min_length=6, max_length=6)]
TURNTABLE_LIMIT_DEG = 360.0
EXAMPLE_JOINTS = [0.5445, -0.8604, -2.0141, -1.2357, 1.1921, 2.0124]
Frame = Literal["object", "base", "camera"]
Units = Literal["m", "mm"]


class StationState(BaseModel):
    """A cloud and where the station stands: what every decision request carries."""

    model_config = ConfigDict(extra="forbid")

    points: Annotated[list[Point], Field(max_length=MAX_POINTS)] = Field(
        default_factory=list,
        description=f"observed points [x, y, z] in `units`, each coordinate within "
        f"+-{COORDINATE_LIMIT_M} m; at most {MAX_POINTS} in JSON (the settings may say fewer; a "
        "PLY body may hold a full scanner frame); empty before the first scan",
    )
    frame: Frame = Field(
        "object",
        description="'object': the part's frame at the given table angle; 'base': the robot's "
        "base (UR's `base`, z up, as in ROS `base`, not `base_link`); 'camera': the scanner's "
        "optical frame at `joints` (z along the view, x right, y down)",
    )
    units: Units = Field("m", description="unit of the points: 'm' or 'mm' (the Zivid SDK's)")
    joints: Joints = Field(description="the robot's current configuration, 6 values [rad]")
    joint_names: list[str] | None = Field(
        None,
        description=f"the name of each `joints` value (any order; ROS /joint_states order), "
        f"the 6 UR names {list(ARM_JOINTS)}; null: that order",
    )
    turntable_deg: Finite = Field(
        ge=-TURNTABLE_LIMIT_DEG, le=TURNTABLE_LIMIT_DEG, description="current table angle [deg]"
    )

    @field_validator("joint_names")
    @classmethod
    def _ur_names(cls, names: list[str] | None) -> list[str] | None:
        if names is not None and sorted(names) != sorted(ARM_JOINTS):
            raise ValueError(f"must name each of {list(ARM_JOINTS)} once, got {names}")
        return names


class ScanPose(BaseModel):
    """Where one earlier scan was taken from."""

    model_config = ConfigDict(extra="forbid")

    joints: Joints = Field(description="the robot's configuration at the scan [rad], in the "
                           "request's `joint_names` order")  # fmt: skip
    turntable_deg: Finite = Field(
        ge=-TURNTABLE_LIMIT_DEG, le=TURNTABLE_LIMIT_DEG, description="table angle at the scan [deg]"
    )


class NextViewRequest(StationState):
    """What the controller has seen and where the station stands (stateless).

    As a binary PLY body (``Content-Type: application/octet-stream``), the cloud is the PLY's
    vertices and every other field is a query parameter (``joints``, ``joint_names`` comma
    separated).
    """

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"points": [], "joints": EXAMPLE_JOINTS, "turntable_deg": 0.0, "scans_done": 0},
                {"points": [[0.01, -0.02, 0.11], [0.0, 0.03, 0.12], [-0.02, 0.0, 0.1],
                            [0.02, 0.01, 0.0]],
                 "frame": "object", "joints": EXAMPLE_JOINTS, "turntable_deg": 60.0,
                 "scans_done": 1, "policy": "heuristic"},
                {"points": [[10.0, -20.0, 110.0], [0.0, 30.0, 120.0], [-20.0, 0.0, 100.0]],
                 "frame": "camera", "units": "mm", "joints": EXAMPLE_JOINTS[::-1],
                 "joint_names": list(ARM_JOINTS[::-1]), "turntable_deg": 0.0, "scans_done": 1},
            ]
        },
    )  # fmt: skip

    scans_done: Annotated[int, NotBool] = Field(
        0, ge=0, le=1000, description="scans taken so far on this part"
    )
    policy: str | None = Field(
        None, max_length=128, description="decision policy name (GET /policies); default if null"
    )
    action_type: Literal["3t1r", "3t3r"] | None = Field(
        None, description="action variant; the policy's own if null"
    )
    scan_poses: Annotated[list[ScanPose], Field(max_length=1000)] | None = Field(
        None,
        description="where each scan so far was taken from (JSON bodies only): a shape-prior "
        "policy counts what those views saw as seen; null: only the current pose, when "
        "`scans_done` > 0 (the controller asks after scanning there). Sessions keep them.",
    )


class ScanRequest(StationState):
    """The newest scan of a session (only that scan), taken at ``joints`` and ``turntable_deg``.

    Empty before the first scan. As a PLY body, the other fields are query parameters.
    """

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"points": [], "joints": EXAMPLE_JOINTS, "turntable_deg": 0.0},
                {"points": [[10.0, -20.0, 610.0], [0.0, 30.0, 620.0], [-20.0, 0.0, 600.0]],
                 "frame": "camera", "units": "mm", "joints": EXAMPLE_JOINTS,
                 "turntable_deg": 60.0},
            ]
        },
    )  # fmt: skip

    frame: Frame = Field(
        "camera",
        description="'camera' (default): the scanner's optical frame at `joints`; 'object' or "
        "'base' as in POST /next-view",
    )


class SessionCreate(BaseModel):
    """A new inspection session: one part, from its first view to the last."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{}, {"policy": "heuristic", "part_id": "stator-0042"}]},
    )

    policy: str | None = Field(
        None, max_length=128, description="decision policy name (GET /policies); default if null"
    )
    action_type: Literal["3t1r", "3t3r"] | None = Field(
        None, description="action variant; the policy's own if null"
    )
    part_id: str | None = Field(None, max_length=256, description="the controller's own label")


class CameraPose(BaseModel):
    """The camera's optical frame (z along the view, x right, y down) in the robot base frame."""

    position: list[float] = Field(description="[x, y, z] [m]")
    quaternion_xyzw: list[float] = Field(description="unit quaternion [x, y, z, w]")
    frame: Literal["base"] = "base"


class JointPath(BaseModel):
    """Timed joint path from the request's joints to ``joint_target``."""

    t: list[float] = Field(description="sample times [s], from 0")
    q: list[list[float]] = Field(description="N x 6 joint positions [rad]")


class ViewOut(BaseModel):
    """The view in the cell's terms (spherical around the part's centre, turntable frame)."""

    phi_deg: float
    theta_deg: float
    r_m: float
    alpha_deg: float
    beta_deg: float


class CloudOut(BaseModel):
    """What became of the request's points (``vppservice.cloud_input.CloudReport``)."""

    received: int = Field(description="points in the request")
    non_finite: int = Field(description="dropped for a NaN or Inf coordinate")
    outside_region: int = Field(
        description="dropped outside the part's region (clamp plate, table, background)"
    )
    downsampled: bool = Field(description="voxel-downsampled (more points than max_points)")
    used: int = Field(description="points the decision used")


class Duration(BaseModel):
    """builtin_interfaces/Duration."""

    sec: int
    nanosec: int


class TrajectoryPoint(BaseModel):
    """trajectory_msgs/JointTrajectoryPoint (no accelerations or efforts)."""

    positions: list[float] = Field(description="[rad], in `joint_names` order")
    velocities: list[float] = Field(description="[rad/s], in `joint_names` order")
    time_from_start: Duration


class JointTrajectoryOut(BaseModel):
    """``joint_path`` shaped like ROS 2 trajectory_msgs/JointTrajectory (no header)."""

    joint_names: list[str] = Field(description="the request's joint_names order, else UR's")
    points: list[TrajectoryPoint]


_RESPONSE_EXAMPLE: dict[str, Any] = {
    "camera_pose": {"position": [0.21, 0.62, 0.93],
                    "quaternion_xyzw": [0.92, 0.0, 0.0, 0.38], "frame": "base"},
    "turntable_deg": 0.0,
    "joint_target": [0.61, -0.95, -1.9, -1.3, 1.2, 2.1],
    "joint_path": {"t": [0.0, 0.02], "q": [EXAMPLE_JOINTS,
                                           [0.61, -0.95, -1.9, -1.3, 1.2, 2.1]]},
    "duration_s": 0.02,
    "fallback_used": False,
    "policy": "shape_prior",
    "action_type": "3t1r",
    "view": {"phi_deg": 90.0, "theta_deg": 45.0, "r_m": 0.6, "alpha_deg": 0.0,
             "beta_deg": 0.0},
    "candidates_tried": 1,
    "timings_ms": {"encode": 0.4, "policy": 1.6, "body": 2.1, "ik": 0.3,
                   "collision": 0.9, "plan": 40.2, "total": 46.0,
                   "receive": 0.2, "parse": 0.3, "cloud": 0.5},
    "cloud": {"received": 4, "non_finite": 0, "outside_region": 0,
              "downsampled": False, "used": 4},
    "trajectory": {"joint_names": list(ARM_JOINTS), "points": [
        {"positions": EXAMPLE_JOINTS, "velocities": [0.0] * 6,
         "time_from_start": {"sec": 0, "nanosec": 0}},
        {"positions": [0.61, -0.95, -1.9, -1.3, 1.2, 2.1],
         "velocities": [0.0] * 6,
         "time_from_start": {"sec": 0, "nanosec": 20000000}}]},
    "coverage_estimate": {"value_pct": 63.4, "low_pct": 60.1, "high_pct": 66.2,
                          "basis": "coverable", "scans": 2, "known_shape": True,
                          "evidence": "views", "fit_mm": 4.1, "unexplained_pct": 21.5},
    "done": False,
    "done_reason": None,
}  # fmt: skip


class CoverageEstimateOut(BaseModel):
    """How much of the part the scans so far have covered, estimated from the cloud and the
    scans' poses alone (``agents.inspection``; docs/inspection.md)."""

    value_pct: float = Field(description="estimated coverage [% of the basis]")
    low_pct: float = Field(description="lower end of the 90 % interval [%]")
    high_pct: float = Field(description="upper end of the 90 % interval [%]")
    basis: Literal["coverable", "surface"] = Field(
        description="coverable: of the surface any view of the cell's sector can see")
    scans: int = Field(description="scans the estimate is about")
    known_shape: bool = Field(description="the part resembles the library (else the interval "
                              "is widened: a part of another product)")  # fmt: skip
    evidence: Literal["views", "rays", "cloud"] = Field(
        description="views: every scan from one of the prior's candidate views; rays: some "
        "scan off them, what it showed of each library part ray cast from its pose; cloud: "
        "only what the cloud explains (a prior without meshes, scans without poses: a wider "
        "interval)")
    fit_mm: float | None = Field(
        description="how far the cloud lies from the best library part [mm] (None: no cloud)")
    unexplained_pct: float | None = Field(
        default=None, description="share of the surface the best library part shows to the "
        "views taken that the cloud lacks [%]: high for a part of another product, which "
        "widens the interval (None: no cloud, or cloud evidence)")


class NextViewResponse(BaseModel):
    """The next reachable view and the planned, collision-free, timed path to it."""

    model_config = ConfigDict(json_schema_extra={"examples": [_RESPONSE_EXAMPLE]})

    camera_pose: CameraPose
    turntable_deg: float = Field(description="table angle to turn to before the scan [deg]")
    joint_target: list[float] = Field(description="6 joint values of the view [rad]")
    joint_path: JointPath
    duration_s: float = Field(description="path duration [s]")
    fallback_used: bool = Field(description="the policy's own view was not reachable")
    policy: str
    action_type: str
    view: ViewOut
    candidates_tried: int
    timings_ms: dict[str, float] = Field(
        description="per stage [ms]: encode, policy, body (collision body from the cloud), ik, "
        "collision, plan (geometric planning and time parametrisation), total (the decision); "
        "and receive (the body's upload), parse (PLY or JSON), cloud (the cloud's "
        "normalisation: vppservice.cloud_input)"
    )
    cloud: CloudOut
    trajectory: JointTrajectoryOut
    coverage_estimate: CoverageEstimateOut | None = Field(
        None, description="the coverage of the scans so far (None: no shape prior is served "
        "to estimate with)")  # fmt: skip
    done: bool = Field(False, description="the part is done: the estimate's stop bound reached "
                       "the goal, or the scan cap; the next view is still valid (one more scan "
                       "may be taken)")  # fmt: skip
    done_reason: Literal["estimate", "scan_cap"] | None = None


class ScanRecordOut(BaseModel):
    """One scan of a session and the view it led to."""

    scan: int = Field(description="scans before this request (0: the first view, no scan yet)")
    cloud: CloudOut
    joints: list[float] = Field(description="where the scan was taken [rad], UR order")
    turntable_deg: float
    next_joint_target: list[float]
    next_turntable_deg: float
    fallback_used: bool
    coverage_estimate: CoverageEstimateOut | None = None
    done: bool = False


class ScanResponse(NextViewResponse):
    """The next view of a session, after adding the scan to its cumulative cloud."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{**_RESPONSE_EXAMPLE, "session_id": "9c1e0a6d4e57",
                                         "scans_done": 1, "voxels": 812}]}
    )  # fmt: skip

    session_id: str
    scans_done: int = Field(description="scans in the session's cloud, this one included")
    voxels: int = Field(description="occupied voxels of the session's cumulative cloud")


class SessionOut(BaseModel):
    """An inspection session's state."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{
            "session_id": "9c1e0a6d4e57", "part_id": "stator-0042", "policy": None,
            "action_type": None, "scans_done": 0, "voxels": 0, "voxel_m": 0.004, "idle_s": 0.0,
            "expires_in_s": 1800.0, "history": [], "points": None}]}
    )  # fmt: skip

    session_id: str
    part_id: str | None
    policy: str | None
    action_type: str | None
    scans_done: int
    voxels: int = Field(description="occupied 4 mm voxels of the cumulative cloud")
    voxel_m: float
    idle_s: float = Field(description="since the last request [s]")
    expires_in_s: float = Field(description="left before it expires if idle [s]")
    history: list[ScanRecordOut]
    points: list[list[float]] | None = Field(
        None, description="voxel centroids of the cumulative cloud [m], object frame (?points=1)"
    )


class PolicyInfo(BaseModel):
    """One decision policy on offer."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"name": "ppo_dense_3t1r", "kind": "learned", "action_types": ["3t1r"],
                          "n_points": 1024, "default": True}]
        }
    )  # fmt: skip

    name: str
    kind: Literal["learned", "shape_prior", "heuristic"]
    action_types: list[str]
    n_points: int
    default: bool


class HealthResponse(BaseModel):
    """Readiness of the process that answers: 200 only when its policies and cells are loaded.

    "degraded": loaded without the default policy (``error`` says why); the others answer.
    """

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"status": "ready", "default_policy": "shape_prior",
                          "policies": ["heuristic", "ppo_dense_3t1r"], "cells": 2,
                          "error": None, "version": "0.2.0", "commit": "6ce450e",
                          "policy_sha256": {"ppo_dense_3t1r.zip": "8753...faade"},
                          "pid": 4242}]
        }
    )  # fmt: skip

    status: Literal["ready", "loading", "failed", "degraded"]
    default_policy: str
    policies: list[str]
    cells: int
    error: str | None = None
    version: str = Field(description="the motorvpp package version")
    commit: str = Field(description="the source's git commit (VPP_COMMIT, or git), or 'unknown'")
    policy_sha256: dict[str, str] = Field(
        default_factory=dict, description="sha256 of each policy file loaded (file name -> hex)"
    )
    pid: int = Field(description="the answering worker process (readiness is per process)")


class LivenessResponse(BaseModel):
    """The process's event loop answers (says nothing about readiness)."""

    model_config = ConfigDict(json_schema_extra={"examples": [{"status": "alive", "pid": 4242}]})

    status: Literal["alive"]
    pid: int


class FieldError(BaseModel):
    """One invalid field: where it is, what is wrong (the input is never echoed)."""

    loc: list[str | int] = Field(description='e.g. ["body", "joints", 2] or ["query", "frame"]')
    msg: str
    type: str


class NoViewDetail(BaseModel):
    """Why no reachable view with a planned path was found (409)."""

    reason: Literal["no_reachable_view"]
    last_failure: str
    tried: int
    message: str


class ErrorResponse(BaseModel):
    """Every refused or failed request: ``detail`` says why, ``request_id`` finds its log line.

    ``detail`` is a message (413, 415, 500, 503), the list of invalid fields (422), or the
    no-view reason (409).
    """

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {"detail": [{"loc": ["body", "joints", 2], "msg": "joint 2 = 4.0 must be in "
                             "[-3.1416, 3.1416] rad", "type": "value_error"}],
                 "request_id": "3f2b9c1e0a6d4e57b1c2d3e4f5a6b7c8"},
                {"detail": "all 2 cells are busy and 8 requests wait; retry later",
                 "request_id": "3f2b9c1e0a6d4e57b1c2d3e4f5a6b7c8"},
            ]
        }
    )  # fmt: skip

    detail: str | list[FieldError] | NoViewDetail
    request_id: str = Field(description="the X-Request-ID of the request (given or made)")
