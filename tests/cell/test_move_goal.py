"""The end configuration of a move: where the nearest IK solution's straight line is blocked,
another branch's straight line to the same camera pose is taken instead of a search."""

import numpy as np

from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.planning import decide, discover_planners
from agents.scanner import CameraModel
from vppservice.demo import SimulatedStation


def test_a_blocked_nearest_branch_gives_way_to_a_straight_move_to_another():
    """The default planner's inspection of generated motor 20: its fourth move's nearest
    solution lies across the part (a reconfiguration RRTConnect took 6.4 s of motion for)."""
    camera = CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    planner = discover_planners(camera)["shape_prior"]
    cell = Cell.default()
    station = SimulatedStation.generated(20, camera.replace(binning=8))
    poses, blocked = [], []
    for k in range(5):
        d = decide(cell, planner, station.cloud(2048), station.q, k, ranges, scan_poses=poses)
        nearest = cell.reach(d.T_base_camera, d.turntable_deg, station.q).q
        line = np.stack([station.q, nearest])
        if not cell.check_path(line, d.turntable_deg):
            blocked.append((station.q.copy(), nearest, d))
        poses.append((d.q_target, d.turntable_deg))
        station.scan(d.q_target, d.turntable_deg)
    assert blocked, "no move of this inspection had its nearest branch blocked"
    for q_start, nearest, d in blocked:
        goal = d.q_target
        assert not np.allclose(goal, nearest)  # another branch
        np.testing.assert_allclose(cell.fk(goal), cell.fk(nearest), atol=1e-9)  # same pose
        assert cell.check_path(np.stack([q_start, goal]), d.turntable_deg)
        assert cell.plan(q_start, goal, d.turntable_deg).method == "straight"


def test_a_free_nearest_line_is_kept(motor_cell):
    cell = motor_cell
    q = cell.q_home
    T = cell.fk(q + np.array([0.2, -0.1, 0.1, 0.0, 0.1, 0.0]))
    reach = cell.reach(T, 0.0, q)
    assert reach.ok
    np.testing.assert_array_equal(cell.move_goal(T, 0.0, q, reach.q), reach.q)
