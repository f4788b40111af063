"""The planner node with real rclpy: a scanner's organised frame and UR's joint states in, the
service's own answer out; malformed input refused without stopping the node."""

from __future__ import annotations

import json
from urllib.parse import urlencode

import numpy as np
import pytest
from fastapi.testclient import TestClient

from agents.cell.model import ARM_JOINTS
from motorgen.spec import COMPONENTS
from vppros.cloud import cloud_message
from vppros.messages import trajectory_positions
from vppservice.app import create_app
from vppservice.ply import write_organised_ply
from vppservice.settings import ServiceSettings

CAMERA = "zivid_optical_frame"


@pytest.fixture(scope="module")
def cell(make_cell, station, frame):
    """A heuristic planner that has taken the station's scan at the joints it was taken at."""
    cell = make_cell(policy="heuristic")
    cell.publish_joints(station.q, station.turntable_deg)
    report = cell.publish_scan(cloud_message(frame, CAMERA, cell.stamp()))
    assert report["accepted"], report
    return cell


@pytest.fixture(scope="module")
def planned(cell):
    """The node's answer to ``~/plan_next_view`` and the trajectory it published."""
    trajectories = cell.program.trajectories.count
    success, message = cell.plan()
    assert success, message
    trajectory = cell.program.trajectories.after(trajectories, 30.0, "trajectory")
    return json.loads(message), trajectory


def test_a_scan_in_the_camera_frame_is_placed_with_its_joints_and_cropped_to_the_part(cell, frame):
    report = cell.program.scan_reports.last
    assert report["scans_done"] == 1 and report["frame_id"] == CAMERA
    cloud = report["cloud"]
    assert cloud["received"] == frame.shape[0] * frame.shape[1]
    assert cloud["non_finite"] == np.isnan(frame[..., 0]).sum()  # the NaN holes, dropped
    assert cloud["used"] > 1000


def test_plan_next_view_publishes_a_trajectory_of_the_six_ur_joints(planned, station):
    answer, trajectory = planned
    assert list(trajectory.joint_names) == list(ARM_JOINTS)
    path = trajectory_positions(trajectory)
    np.testing.assert_allclose(path[0], station.q, atol=5e-7)  # from where the arm stands
    np.testing.assert_allclose(path[-1], answer["joint_target"], atol=5e-7)
    assert all(len(p.velocities) == 6 for p in trajectory.points)
    assert not any(trajectory.points[0].velocities) and not any(trajectory.points[-1].velocities)
    assert answer["scans_done"] == 1 and answer["policy"] == "heuristic"


def test_the_view_pose_and_the_table_target_go_out_with_it(cell, planned):
    answer, _ = planned
    pose = cell.poses.last
    assert pose.header.frame_id == "base"
    p = pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], answer["camera_pose"]["position"])
    assert cell.tables.last.data == pytest.approx(answer["turntable_rad"])


@pytest.fixture(scope="module")
def http_answer(station, frame):
    """``POST /next-view`` of the same frame (as the scanner's PLY), joints and table angle.

    Beyond ``max_points`` the service voxel-downsamples to the grid the node's session keeps,
    so both decide on the same points.
    """
    app = create_app(ServiceSettings(cells=1, max_points=1))
    query = {"frame": "camera", "units": "m", "joints": ",".join(repr(float(v)) for v in station.q),
             "turntable_deg": station.turntable_deg, "scans_done": 1,
             "policy": "heuristic"}  # fmt: skip
    with TestClient(app) as client:
        assert app.state.loader.wait(120.0), app.state.loader.error
        response = client.post(f"/next-view?{urlencode(query)}", content=write_organised_ply(frame),
                               headers={"Content-Type": "application/octet-stream"})  # fmt: skip
    assert response.status_code == 200, response.text
    return response.json()


def test_the_answer_is_what_post_next_view_answers_for_the_same_cloud_and_joints(
    planned, http_answer
):
    answer, trajectory = planned
    assert answer["joint_target"] == http_answer["joint_target"]
    assert answer["turntable_deg"] == http_answer["turntable_deg"]
    assert answer["camera_pose"]["position"] == http_answer["camera_pose"]["position"]
    assert answer["coverage_estimate"] is not None  # the shape prior is served: an estimate
    for name in ("coverage_estimate", "done", "done_reason"):
        assert answer[name] == http_answer[name], name
    http_points = http_answer["trajectory"]["points"]
    assert [list(p.positions) for p in trajectory.points] == [p["positions"] for p in http_points]


def test_a_late_subscriber_gets_the_last_trajectory(cell, planned):
    from trajectory_msgs.msg import JointTrajectory

    from vppros.node import LATCHED
    from vppros.sim.program import Inbox

    _, trajectory = planned
    late = Inbox()
    name = cell.planner.get_fully_qualified_name()
    sub = cell.program.create_subscription(JointTrajectory, f"{name}/trajectory", late.put, LATCHED)
    try:
        assert late.after(0, 30.0, "latched trajectory").points == trajectory.points
    finally:
        cell.program.destroy_subscription(sub)


def _malformed(frame: np.ndarray, change: str, stamp):
    msg = cloud_message(frame, CAMERA, stamp)
    if change == "no x field":
        msg.fields = [f for f in msg.fields if f.name != "x"]
    elif change == "wrong point step":
        msg.point_step = 12
    elif change == "empty":
        msg.height, msg.width, msg.row_step, msg.data = 1, 0, 0, b""
    elif change == "all NaN":
        msg = cloud_message(np.full_like(frame, np.nan), CAMERA, stamp)
    elif change == "unknown frame":
        msg.header.frame_id = "camera_link"
    return msg


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ("no x field", "no field 'x'"),
        ("wrong point step", "does not fit in point_step 12"),
        ("empty", "holds no point"),
        ("all NaN", "none of the"),
        ("unknown frame", "'camera_link' is none of"),
    ],
)
def test_a_malformed_cloud_is_refused_and_the_node_keeps_answering(
    make_cell, station, frame, change, reason
):
    cell = make_cell(policy="heuristic")
    cell.publish_joints(station.q, station.turntable_deg)
    report = cell.publish_scan(_malformed(frame, change, cell.stamp()))
    assert not report["accepted"] and reason in report["reason"]
    success, message = cell.plan()
    assert not success and "the newest scan was refused" in message and reason in message
    assert cell.publish_scan(cloud_message(frame, CAMERA, cell.stamp()))["accepted"]
    success, message = cell.plan()
    assert success, message
    assert json.loads(message)["scans_done"] == 1


def test_without_joint_states_planning_fails_naming_the_missing_joints(make_cell):
    success, message = make_cell(policy="heuristic").plan()
    assert not success
    assert "no joint state yet" in message and "turntable_joint" in message


def test_joints_outside_their_limits_fail_as_post_next_view_refuses_them(make_cell, station):
    cell = make_cell(policy="heuristic")
    q = station.q.copy()
    q[ARM_JOINTS.index("elbow_joint")] = 4.0
    cell.publish_joints(q, 0.0)
    success, message = cell.plan()
    assert not success and "elbow_joint = 4.0 must be in" in message


def test_the_condition_service_answers_the_report_of_the_scans_so_far(cell):
    success, message = cell.condition()
    assert success, message
    report = json.loads(message)
    assert report["scans_done"] == 1
    assert [c["component"] for c in report["components"]] == list(COMPONENTS)
    assert {c["state"] for c in report["components"]} <= {"present", "missing", "damaged",
                                                          "unseen"}  # fmt: skip


def test_a_condition_report_before_any_scan_is_refused(make_cell):
    success, message = make_cell(policy="heuristic").condition()
    assert not success and "no scan yet" in message


def test_a_new_part_starts_from_an_empty_cloud(make_cell, station, frame):
    cell = make_cell(policy="heuristic")
    cell.publish_joints(station.q, station.turntable_deg)
    assert cell.publish_scan(cloud_message(frame, CAMERA, cell.stamp()))["accepted"]
    first = cell.planner.session.record.session_id
    assert cell.new_part()["session_id"] != first
    success, message = cell.plan()
    assert success, message
    assert json.loads(message)["scans_done"] == 0
