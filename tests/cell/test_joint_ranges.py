"""Joint walls: shown by the geometry, and used to fail early and to pick joinable solutions."""

import coal
import numpy as np
import pytest

from agents.cell import T_turntable_view
from agents.cell.ik import nearest_first
from agents.cell.joint_ranges import JointWalls


def test_shoulder_lift_wall_holds_for_every_pan_angle_with_depth_to_spare(cell):
    """At lift 90 deg the upper arm mesh is inside the table for every pan angle: sampled at
    0.5 deg, each sample deeper than the upper arm can move between two samples."""
    ((joint, deg),) = cell.config.planner.joint_walls_deg
    assert joint == 1
    step = np.deg2rad(0.5)
    radius = cell.motion_radii["upper_arm"][0]
    for pan in np.arange(0.0, 2 * np.pi, step):
        q = np.array([pan, np.deg2rad(deg), 0.0, 0.0, 0.0, 0.0])
        bodies = {g: (geo, T) for g, geo, T in cell.geometry_placements(q, 0.0)}
        arm, T_arm = bodies["upper_arm"]
        table, T_table = bodies["table"]
        result = coal.DistanceResult()
        coal.distance(arm, coal.Transform3s(T_arm[:3, :3], T_arm[:3, 3]), table,
                      coal.Transform3s(T_table[:3, :3], T_table[:3, 3]), coal.DistanceRequest(),
                      result)  # fmt: skip
        assert result.min_distance < -radius * step / 2, np.rad2deg(pan)


def test_plan_across_the_wall_fails_at_once_with_the_reason(cell, monkeypatch):
    def no_search(*_):
        raise AssertionError("the planner searched between disconnected ranges")

    monkeypatch.setattr(cell._planner, "plan", no_search)
    q_other = cell.q_home.copy()
    q_other[1] += 2 * np.pi  # the same arm, across the wall at 90 deg
    assert cell.is_valid(q_other, 0.0)
    res = cell.plan(cell.q_home, q_other, 0.0)
    assert not res.ok and res.reason == "joint_wall" and "90.0 deg" in res.detail


def test_reach_returns_the_solution_on_the_current_side_of_the_wall(cell):
    q_other = cell.q_home.copy()
    q_other[1] += 2 * np.pi
    T = cell.T_base_turntable @ T_turntable_view(80.0, 40.0, 0.6)
    for q_ref in (cell.q_home, q_other):
        res = cell.reach(T, 0.0, q_ref)
        assert res.ok
        assert (res.q[1] > np.pi / 2) == (q_ref[1] > np.pi / 2)
        assert cell.plan(q_ref, res.q, 0.0).ok


def test_piece_keeps_the_nearest_equivalent_on_the_reference_side_or_drops_it():
    lower, upper = np.full(6, -2 * np.pi), np.full(6, 2 * np.pi)
    walls = JointWalls([(1, 90.0)], lower, upper)
    q_ref = np.zeros(6)
    q_ref[1] = np.deg2rad(200.0)  # in (90, 360)
    lo, hi = walls.piece(q_ref)
    assert np.rad2deg([lo[1], hi[1]]) == pytest.approx([90.0, 360.0])
    assert np.array_equal(np.delete(lo, 1), np.delete(lower, 1))
    rows = [(0, np.deg2rad(-100.0), 0, 0, 0, 0)]  # its +360 equivalent (260) is on q_ref's side
    rows.append((0, np.deg2rad(45.0), 0, 0, 0, 0))  # 405 is outside the limits, -315 across
    (out,) = nearest_first(rows, q_ref, lo, hi)
    assert out[1] == pytest.approx(np.deg2rad(260.0))
    assert walls.crossed(np.zeros(6), q_ref) == (1, pytest.approx(90.0))
