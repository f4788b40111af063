"""One part's inspection as the node holds it, kept as the service keeps a session.

The record is the service's own (``vppservice.sessions.Session``: the cumulative cloud as the
environment's voxel grid, the scans done, one history entry per scan), and a scan enters it as
``POST /sessions/{id}/scans`` adds one: normalised by ``vppservice.cloud_input.normalise_cloud``
(finite, metres, in the object frame through the cell's kinematics at the joints the scan was
taken at, cropped to the part's region; no downsampling: the voxel grid is the downsampling),
then added to the grid. The decision is ``Runtime.decide`` on the grid's centroids from the
current joints, with the scans' poses, and the coverage estimate ``Runtime.estimate`` of the same
cloud and poses beside it, exactly as the service answers a session's scan.
"""

from __future__ import annotations

import sys
from typing import NamedTuple

import numpy as np

from agents.inspection import CoverageEstimate, StopDecision
from agents.planning import Decision
from vppros.errors import VppRosError
from vppros.joints import JointReading
from vppservice.cloud_input import CloudReport, PartRegion, normalise_cloud
from vppservice.runtime import Runtime
from vppservice.sessions import Session, new_session

__all__ = ["InspectionSession", "SessionAnswer"]


class SessionAnswer(NamedTuple):
    """The next view and what the scans so far say about the part.

    Attributes:
        decision: the next view and its path.
        estimated: the coverage estimate and the stop rule's verdict (``Runtime.estimate``;
            None when no shape prior is served to estimate with).
    """

    decision: Decision
    estimated: tuple[CoverageEstimate, StopDecision] | None


class InspectionSession:
    """The scans of one part and the next view from them.

    Args:
        runtime: the service's runtime (planners, cells, frames).
        policy: the planner's name (None: the runtime's default).
        action_type: "3t1r" | "3t3r" | None (the planner's own).

    Attributes:
        record: the service's session record.
        T_base_cameras: 4x4 camera pose of each scan in the base frame (for the markers).
        refusal: why the newest cloud was refused ("" if it was not): the next plan fails with
            it, as it would otherwise silently leave that scan out.
    """

    def __init__(self, runtime: Runtime, policy: str | None, action_type: str | None) -> None:
        self.runtime = runtime
        self.record: Session = new_session(policy, action_type, part_id=None)
        self.region = PartRegion.of_cell(runtime.cells.template)
        self.T_base_cameras: list[np.ndarray] = []
        self.refusal = ""

    @property
    def scans_done(self) -> int:
        return self.record.scans_done

    def add_scan(self, points: np.ndarray, frame: str, taken_at: JointReading) -> CloudReport:
        """Add one scan to the cumulative cloud.

        Args:
            points: (N, 3) the scan [m] in ``frame``, NaN rows allowed.
            frame: "camera" (optical frame at ``taken_at``), "base" or "object".
            taken_at: the joints and table angle the scan was taken at.

        Returns:
            What became of its points.

        Raises:
            CloudInputError: no finite point, a coordinate beyond the station, or too few points
                on the part (``vppservice.cloud_input``).
        """
        runtime, q, table_deg = self.runtime, taken_at.q, taken_at.turntable_deg
        T_object_frame = runtime.frame_transform(frame, q, table_deg)
        cloud = normalise_cloud(points, "m", frame, T_object_frame, self.region, sys.maxsize)
        record = self.record
        record.voxels.add(cloud.points_object)
        record.scans_done += 1
        record.history.append({"scan": len(record.history), "cloud": cloud.report._asdict(),
                               "joints": q.tolist(), "turntable_deg": table_deg})  # fmt: skip
        T_base_object = np.linalg.inv(runtime.frame_transform("base", q, table_deg))
        self.T_base_cameras.append(T_base_object @ runtime.frame_transform("camera", q, table_deg))
        self.refusal = ""
        return cloud.report

    def condition(self) -> dict:
        """The condition report of the scans so far (``Runtime.condition``), as JSON data.

        Raises:
            VppRosError: no scan yet, or too little of the part in the cloud.
        """
        record = self.record
        if record.scans_done < 1:
            raise VppRosError("no scan yet: a condition report needs at least one")
        try:
            report = self.runtime.condition(record.voxels.centroids(), record.scan_poses())
        except ValueError as exc:
            raise VppRosError(str(exc)) from None
        return {"session_id": record.session_id, "scans_done": record.scans_done,
                **report.as_dict()}  # fmt: skip

    def decide(self, current: JointReading) -> SessionAnswer:
        """The next view from the cumulative cloud and the current joints (``Runtime.decide``),
        and the cloud's coverage estimate (``Runtime.estimate``)."""
        record, runtime = self.record, self.runtime
        poses = record.scan_poses()
        points = record.voxels.centroids()
        decision = runtime.decide(
            points, "object", current.q, current.turntable_deg, record.scans_done,
            record.policy, record.action_type, poses,
        )  # fmt: skip
        estimated = runtime.estimate(points, record.scans_done, poses)
        return SessionAnswer(decision, estimated)
