"""The check resolution: the motion bound holds, and the dense check keeps its promise."""

import dataclasses
import itertools

import numpy as np
import pinocchio as pin
import pytest

from agents.cell import Cell, T_turntable_view, stand_in_motor
from agents.cell.cell import DEFAULT_YAML
from agents.cell.config import load_config
from agents.cell.resolution import densify


def _points_in_base(cell, q):
    """Every enclosing point of every robot body in the base frame at q [rad]."""
    model, data = cell._kin.model, cell._kin.model.createData()
    q7 = np.zeros(model.nq)
    q7[:6] = q
    pin.forwardKinematics(model, data, q7)
    out = []
    for b in cell._robot:
        M = data.oMi[b.joint]
        out.append(b.points @ M.rotation.T + M.translation)
    return np.concatenate(out)


def test_no_body_point_moves_further_than_the_bound_over_random_steps(cell):
    rng = np.random.default_rng(0)
    radii = cell._motion_bound.all
    for _ in range(300):
        q = rng.uniform(cell.lower, cell.upper)
        dq = rng.normal(0.0, 0.05, 6) * (rng.random(6) < 0.5)
        moved = np.linalg.norm(_points_in_base(cell, q + dq) - _points_in_base(cell, q), axis=1)
        # the chord is at most the arc the bound is for
        assert moved.max() <= np.abs(dq) @ radii + 1e-12


def test_the_wrist_bodies_move_relative_to_each_other_no_further_than_the_wrist_bound(cell):
    """The wrist pass's bound: a point of the further body, seen from the nearer one's joint
    frame, moves at most |dq| . wrist over random steps."""
    model, data = cell._kin.model, cell._kin.model.createData()
    bound = cell._motion_bound
    bodies = {b.group: b for b in cell._robot}
    assert bound.wrist_pairs and bound.wrist[:3].max() == 0.0
    assert np.all(bound.wrist <= bound.all)

    def seen_from(a, b, q):
        q7 = np.zeros(model.nq)
        q7[:6] = q
        pin.forwardKinematics(model, data, q7)
        M = data.oMi[bodies[a].joint].inverse() * data.oMi[bodies[b].joint]
        return bodies[b].points @ M.rotation.T + M.translation

    rng = np.random.default_rng(1)
    for _ in range(200):
        q = rng.uniform(cell.lower, cell.upper)
        dq = rng.normal(0.0, 0.05, 6) * (rng.random(6) < 0.5)
        for pair in bound.wrist_pairs:
            a, b = sorted(pair, key=lambda g: bodies[g].joint)
            moved = np.linalg.norm(seen_from(a, b, q + dq) - seen_from(a, b, q), axis=1)
            assert moved.max() <= np.abs(dq) @ bound.wrist + 1e-12, (a, b)


@pytest.mark.parametrize("coarse_m", [None, 0.3])
def test_a_path_the_two_pass_check_passes_keeps_every_pair_beyond_margin_minus_slack(
    coarse_m, pairwise_collides
):
    """Paths between near-contact views (the coarse pass's hard case): every path the check
    passes, sampled at 4 mm of point motion, keeps each pair beyond its margin minus the slack
    (pair by pair, the exact mesh); and the check passes some and rejects some. With the
    configured coarse margin, and with 0.3 m (coarse samples 0.6 m apart: a coarse pass that
    trusted its samples without their extra margin passes paths through contact there)."""
    config = load_config(DEFAULT_YAML)
    if coarse_m is not None:
        planner = dataclasses.replace(config.planner, coarse_margin_m=coarse_m)
        config = dataclasses.replace(config, planner=planner)
    cell, slack = Cell(config), config.planner.check_slack_m
    cell.set_object(mesh=stand_in_motor())
    rng = np.random.default_rng(5)
    views = []
    for phi, theta, r in ((50.0, 60.0, 0.35), (90.0, 25.0, 0.4), (130.0, 65.0, 0.35),
                          (70.0, 45.0, 0.5), (110.0, 35.0, 0.36)):  # fmt: skip
        res = cell.reach(cell.T_base_turntable @ T_turntable_view(phi, theta, r), 0.0, cell.q_home)
        assert res.ok
        views.append(res.q)
    passed = rejected = 0
    for i in range(24):
        a = views[i % len(views)]
        b = views[(i * 3 + 1) % len(views)] + rng.normal(0.0, 0.5, 6)
        path = np.stack([a, b])
        if not cell.check_path(path, 0.0):
            rejected += 1
            continue
        passed += 1
        for q in densify(path, cell._motion_bound.all, 0.004):
            assert not pairwise_collides(cell, q, 0.0, slack), (i, q)
    assert passed >= 5 and rejected >= 3


@pytest.mark.parametrize("coarse_m", [None, 0.3])
def test_a_straight_move_that_grazes_the_turntable_between_free_ends_is_rejected(coarse_m):
    """Straight joint moves of 0.3 m of point motion (by the bound) through a view over the
    table, in seeded random directions, each lowered (bisection on the shoulder lift) until a
    turntable-mounted body comes 10 mm inside its margin, i.e. 2 mm past what the check may
    allow, inside the move while both ends are free: the check must reject every such move,
    also with coarse samples 0.6 m apart (the move is one coarse piece: a coarse pass that
    trusted its two ends without their extra margin would pass it)."""
    config = load_config(DEFAULT_YAML)
    if coarse_m is not None:
        planner = dataclasses.replace(config.planner, coarse_margin_m=coarse_m)
        config = dataclasses.replace(config, planner=planner)
    cell = Cell(config)
    cm, model = cell._collision, cell._kin.model
    gm, gd, data = cm.geom_model, pin.GeometryData(cm.geom_model), model.createData()
    mounted = [k for k, p in enumerate(gm.collisionPairs)
               if cm.groups[p.second] in ("turntable", "plate", "jaw")]  # fmt: skip

    def beyond_margin(q):  # the smallest distance minus margin over the turntable's pairs [m]
        pin.updateGeometryPlacements(model, data, gm, gd, np.append(q, 0.0))
        return min(pin.computeDistance(gm, gd, k).min_distance - cm.margins[k] for k in mounted)

    view = cell.reach(cell.T_base_turntable @ T_turntable_view(90.0, 30.0, 0.4), 0.0, cell.q_home)
    target, steps = -config.planner.check_slack_m - 0.002, np.linspace(-0.15, 0.15, 61)
    rng, grazing = np.random.default_rng(0), 0
    for _ in range(40):
        d = rng.normal(0.0, 1.0, 6)
        d /= np.abs(d) @ cell._motion_bound.all  # 1 m of point motion per unit step

        def move(lift, d=d):
            q = view.q + np.outer(steps, d)
            q[:, 1] += lift
            return q

        lo, hi = np.deg2rad(-40.0), 0.0  # lower: into the turntable; higher: clear
        for _ in range(25):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if min(map(beyond_margin, move(mid))) < target else (lo, mid)
        q = move(hi)
        depth = np.array([beyond_margin(x) for x in q])
        if not (0 < depth.argmin() < len(q) - 1 and depth[[0, -1]].min() >= 0.0):
            continue
        if not (cell.is_valid(q[0], 0.0) and cell.is_valid(q[-1], 0.0)):
            continue
        assert depth.min() < -config.planner.check_slack_m
        assert not cell.check_path(q[[0, -1]], 0.0)
        grazing += 1
    assert grazing >= 3


@pytest.mark.parametrize("wrist_coarse_m", [None, 0.3])
def test_a_wrist_turn_that_swings_the_scanner_through_the_forearm_is_rejected(wrist_coarse_m):
    """Wrist 1 turned from -130 to -200 deg off a view: both ends free, the scanner passes
    through the forearm in between. Those pairs are the wrist pass's alone (the coarse pass
    skips them), so this fails if that pass does not see them. With the configured wrist
    coarse margin, and with 0.3 m: the whole turn (0.54 m of wrist motion by its bound) is one
    coarse piece, which a wrist coarse pass that trusted its free ends without their extra
    margin would pass."""
    config = load_config(DEFAULT_YAML)
    if wrist_coarse_m is not None:
        planner = dataclasses.replace(config.planner, wrist_coarse_margin_m=wrist_coarse_m)
        config = dataclasses.replace(config, planner=planner)
    cell = Cell(config)
    view = cell.reach(cell.T_base_turntable @ T_turntable_view(90.0, 30.0, 0.4), 0.0, cell.q_home)
    a, b = view.q.copy(), view.q.copy()
    a[3] += np.deg2rad(-130.0)
    b[3] += np.deg2rad(-200.0)
    middle = 0.5 * (a + b)
    assert cell.is_valid(a, 0.0) and cell.is_valid(b, 0.0)
    assert ("forearm", "camera") in cell.colliding_pairs(middle, 0.0)
    assert frozenset(("forearm", "camera")) in cell._motion_bound.wrist_pairs
    if wrist_coarse_m is not None:
        span = np.abs(b - a) @ cell._motion_bound.wrist
        assert span <= 2.0 * (config.planner.check_slack_m + wrist_coarse_m)  # one piece
    assert not cell.check_path(np.stack([a, b]), 0.0)


def test_densified_samples_are_at_most_twice_the_slack_apart_for_every_point(cell):
    slack = cell.config.planner.check_slack_m
    q_a = cell.q_home
    q_b = q_a + np.deg2rad([80.0, -30.0, 40.0, 90.0, -60.0, 120.0])
    dense = densify(np.stack([q_a, q_b]), cell._motion_bound.all, 2.0 * slack)
    pts = [_points_in_base(cell, q) for q in dense]
    steps = [np.linalg.norm(b - a, axis=1).max() for a, b in itertools.pairwise(pts)]
    assert max(steps) <= 2.0 * slack
    assert (
        2.0 * slack < cell.config.collision.link_margin + cell.config.collision.environment_margin
    )


def test_check_path_rejects_a_segment_whose_ends_are_free_but_not_its_middle(cell):
    # Shoulder lift from -30 to 150 deg, everything else still: both ends free, the middle
    # sweeps the upper arm through the table.
    q_a = np.deg2rad([0.0, -30.0, 0.0, 0.0, 0.0, 0.0])
    q_b = np.deg2rad([0.0, -150.0, 0.0, 0.0, 0.0, 0.0])
    q_c = q_b.copy()
    q_c[1] += 2 * np.pi
    assert cell.is_valid(q_a, 0.0) and cell.is_valid(q_c, 0.0)
    assert cell.check_path(np.stack([q_a, q_b]), 0.0)  # up through the upright pose
    assert not cell.check_path(np.stack([q_a, q_c]), 0.0)  # down through the table
