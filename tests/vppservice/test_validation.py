"""Every malformed request gets its 4xx with the offending field named, never a 500."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fastapi.testclient import TestClient

from vppservice.app import create_app
from vppservice.ply import write_ply_points
from vppservice.settings import ServiceSettings

Q_OK = [0.5, -0.9, -2.0, -1.2, 1.2, 2.0]


def _body(**overrides) -> dict:
    body = {"points": [[0.0, 0.0, 0.1]] * 8, "joints": Q_OK, "turntable_deg": 0.0}
    body.update(overrides)
    return body


def _loc(response) -> list:
    return response.json()["detail"][0]["loc"]


@pytest.mark.parametrize(
    ("raw", "loc"),
    [
        ('{"points": [[NaN, 0, 0]], "joints": %s, "turntable_deg": 0}', ["body", "points", 0, 0]),
        ('{"points": [[Infinity, 0, 0]], "joints": %s, "turntable_deg": 0}',
         ["body", "points", 0, 0]),
        ('{"points": [], "joints": %s, "turntable_deg": -Infinity}', ["body", "turntable_deg"]),
        ('{"points": [[0, 0]], "joints": %s, "turntable_deg": 0}', ["body", "points", 0, 2]),
        ('{"points": [[0, 0, 120.0]], "joints": %s, "turntable_deg": 0}', ["body", "points", 0, 2]),
        ('{"points": [[0, 0, 0, 0]], "joints": %s, "turntable_deg": 0}', ["body", "points", 0]),
        ('{"points": 3, "joints": %s, "turntable_deg": 0}', ["body", "points"]),
        ('{"points": [], "joints": [0, 0, 0], "turntable_deg": 0}', ["body", "joints"]),
        ('{"points": [], "joints": %s}', ["body", "turntable_deg"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "frame": "world"}', ["body", "frame"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "scans_done": -1}',
         ["body", "scans_done"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "action_type": "6dof"}',
         ["body", "action_type"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "colour": 1}', ["body", "colour"]),
        ('{"points": [', ["body"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "scan_poses": [{"joints": [0, 0], '
         '"turntable_deg": 0}]}', ["body", "scan_poses", 0, "joints"]),
        ('{"points": [], "joints": %s, "turntable_deg": 0, "scan_poses": [{"joints": [0, 0, 0, '
         '0, 0, 0]}]}', ["body", "scan_poses", 0, "turntable_deg"]),
    ],
)  # fmt: skip
def test_malformed_json_is_refused_with_422_naming_the_field(client, raw, loc):
    text = raw % json.dumps(Q_OK) if "%s" in raw else raw
    response = client.post("/next-view", content=text, headers={"Content-Type": "application/json"})
    assert response.status_code == 422, response.text
    assert _loc(response) == loc


def test_joints_outside_the_limits_name_the_joint(client):
    response = client.post("/next-view", json=_body(joints=[0.0, 0.0, 4.0, 0.0, 0.0, 0.0]))
    assert response.status_code == 422
    assert _loc(response) == ["body", "joints", 2]
    assert "[-3.1416, 3.1416]" in response.json()["detail"][0]["msg"]


def test_an_unknown_policy_is_a_422_on_the_policy_field(client):
    response = client.post("/next-view", json=_body(policy="sac_dreams"))
    assert response.status_code == 422 and _loc(response) == ["body", "policy"]


def test_more_points_than_the_limit_is_a_422_on_points(client):
    response = client.post("/next-view", json=_body(points=[[0.0, 0.0, 0.1]] * 5001))
    assert response.status_code == 422 and _loc(response) == ["body", "points"]
    assert "at most 5000" in response.json()["detail"][0]["msg"]


def test_a_body_over_the_byte_limit_is_a_413(client):
    big = np.zeros((40_000, 3), dtype=np.float32)  # 480 kB of PLY > the client's 400 kB
    response = client.post("/next-view", content=write_ply_points(big),
                           params={"joints": ",".join(map(str, Q_OK)), "turntable_deg": 0},
                           headers={"Content-Type": "application/octet-stream"})  # fmt: skip
    assert response.status_code == 413


def test_an_unknown_media_type_is_a_415(client):
    response = client.post("/next-view", content=b"x", headers={"Content-Type": "text/csv"})
    assert response.status_code == 415


@pytest.mark.parametrize(
    ("body", "params", "loc"),
    [
        (b"not a ply", {"joints": ",".join(map(str, Q_OK)), "turntable_deg": 0}, ["body"]),
        (write_ply_points(np.zeros((3, 3)))[:-5], {"joints": ",".join(map(str, Q_OK)),
                                                  "turntable_deg": 0}, ["body"]),
        (write_ply_points(np.full((3, 3), np.nan)), {"joints": ",".join(map(str, Q_OK)),
                                                    "turntable_deg": 0}, ["body", "points"]),
        (write_ply_points(np.full((3, 3), 150.0)), {"joints": ",".join(map(str, Q_OK)),
                                                   "turntable_deg": 0}, ["body", "points"]),
        (write_ply_points(np.zeros((3, 3))), {"joints": "1,2,3", "turntable_deg": 0},
         ["query", "joints"]),
        (write_ply_points(np.zeros((3, 3))), {"joints": "a,b,c,d,e,f", "turntable_deg": 0},
         ["query", "joints", 0]),
        (write_ply_points(np.zeros((3, 3))), {"joints": ",".join(map(str, Q_OK))},
         ["query", "turntable_deg"]),
        (write_ply_points(np.zeros((3, 3))), {"joints": ",".join(map(str, Q_OK)),
                                             "turntable_deg": 0, "speed": 3}, ["query", "speed"]),
        (write_ply_points(np.zeros((3, 3))), {"joints": ",".join(map(str, Q_OK)),
                                             "turntable_deg": 0, "scan_poses": "[]"},
         ["query", "scan_poses"]),
    ],
)  # fmt: skip
def test_malformed_ply_requests_are_422_naming_the_part(client, body, params, loc):
    response = client.post("/next-view", content=body, params=params,
                           headers={"Content-Type": "application/octet-stream"})  # fmt: skip
    assert response.status_code == 422, response.text
    assert _loc(response) == loc


def test_a_cloud_in_the_base_frame_gives_the_object_frame_answer(client, request_json, station):
    from agents.cell import Cell

    T = Cell.default().T_base_object(request_json["turntable_deg"])
    points = np.asarray(request_json["points"])
    in_base = points @ T[:3, :3].T + T[:3, 3]
    a = client.post("/next-view", json=request_json).json()
    b = client.post("/next-view", json={**request_json, "points": in_base.tolist(),
                                        "frame": "base"}).json()  # fmt: skip
    assert np.allclose(a["joint_target"], b["joint_target"], atol=1e-5)
    assert np.allclose(a["camera_pose"]["position"], b["camera_pose"]["position"], atol=1e-5)


def test_the_service_answers_503_until_policies_and_cells_are_loaded():
    app = create_app(ServiceSettings(cells=1))
    client = TestClient(app)  # without the context manager the startup (loading) never runs
    assert client.get("/health").status_code == 503
    assert client.get("/health").json()["status"] == "loading"
    assert client.post("/next-view", json=_body()).status_code == 503


def test_a_default_policy_that_does_not_exist_degrades_health_with_the_reason(tmp_path):
    app = create_app(ServiceSettings(cells=1, policy="missing", policy_dir=tmp_path))
    with TestClient(app) as client:
        assert app.state.loader.wait(60.0)  # loaded, without its default (test_deployment.py)
        health = client.get("/health")
    assert health.status_code == 503 and health.json()["status"] == "degraded"
    assert "missing" in health.json()["error"]


def test_joints_colliding_where_the_robot_stands_are_a_409_with_the_reason(client, request_json):
    from agents.cell import Cell

    q_in_table = [0.0, 0.6, 0.0, 0.0, 0.0, 0.0]  # inside the limits, upper arm down in the table
    assert Cell.default().colliding_pairs(q_in_table, 0.0) == [("upper_arm", "table")]
    response = client.post("/next-view", json={**request_json, "joints": q_in_table})
    assert response.status_code == 409, response.text
    detail = response.json()["detail"]
    assert detail["reason"] == "no_reachable_view"
    assert "current joints collide" in detail["last_failure"] and "table" in detail["last_failure"]
