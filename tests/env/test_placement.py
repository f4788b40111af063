import pickle

import coal
import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from agents.env import View
from agents.env.placement import (
    NOMINAL,
    OFFSET_LIMIT_M,
    Placement,
    PlacementDistribution,
)

TURNED = Placement(yaw_deg=90.0, offset_m=0.01)
STANDING = Placement(yaw_deg=30.0, offset_m=-OFFSET_LIMIT_M, pose="standing")


def _distance(cell, group_a, group_b, turntable_deg=0.0):
    """Smallest coal distance between the bodies of two collision groups at the home pose [m]."""
    bodies = cell.geometry_placements(cell.q_home, turntable_deg)
    best = np.inf
    for ga, geo_a, T_a in bodies:
        for gb, geo_b, T_b in bodies:
            if (ga, gb) != (group_a, group_b):
                continue
            request, result = coal.DistanceRequest(), coal.DistanceResult()
            d = coal.distance(geo_a, coal.Transform3s(T_a[:3, :3], T_a[:3, 3]), geo_b,
                              coal.Transform3s(T_b[:3, :3], T_b[:3, 3]),
                              request, result)  # fmt: skip
            best = min(best, d)
    return best


def _distance_to_surface(mesh, points):
    """Distance of each point to a dense sample of the mesh's surface [m] (~1 mm spacing)."""
    surface, _ = trimesh.sample.sample_surface_even(mesh, 60_000, seed=0)
    return cKDTree(surface).query(points)[0]


def test_nominal_placement_is_the_default_and_leaves_the_part_as_written(make):
    default, nominal = make(), make(placement="nominal")
    _, info_default = default.reset(seed=3, options={"motor_index": 1})
    _, info_nominal = nominal.reset(seed=3, options={"motor_index": 1})
    assert info_default["placement"] == {"yaw_deg": 0.0, "offset_m": 0.0, "pose": "side"}
    assert info_default["ceiling_pct"] == info_nominal["ceiling_pct"]
    u = default.unwrapped
    assert u.assets.mesh is u.motors.mesh(1)  # not even a copy: the numbers of before
    assert u.cell.object_body.T_object_clamp is None


def test_random_placements_are_seeded_and_vary_across_episodes(make):
    env = make(placement="random")
    draws = [env.reset(seed=s, options={"motor_index": 0})[1]["placement"] for s in (1, 2, 1)]
    assert draws[0] == draws[2] and draws[0] != draws[1]
    rng = np.random.default_rng(0)
    many = [PlacementDistribution().sample(rng) for _ in range(200)]
    assert {p.pose for p in many} == {"side", "standing"}
    assert max(abs(p.offset_m) for p in many) <= OFFSET_LIMIT_M
    assert np.ptp([p.yaw_deg for p in many]) > 300.0


@pytest.mark.parametrize("placement", [TURNED, STANDING, Placement(yaw_deg=180.0)])
def test_a_placed_part_rests_in_its_jaws_without_collision(make, placement):
    env = make()
    env.reset(seed=0, options={"motor_index": 2, "placement": placement})
    u = env.unwrapped
    mesh, cell = u.assets.mesh, u.cell
    assert mesh.bounds[0, 2] == pytest.approx(0.0, abs=1e-9)  # on the plate
    plate = np.array(cell.config.layout.plate_size)
    assert np.all(np.abs(mesh.bounds.mean(axis=0)[:2]) < plate[:2] / 2)
    # the jaws close on the part's widest extent (the flange) and do not cut into it
    assert 0.0 < _distance(cell, "jaw", "object") < 0.05
    jaws = [T for g, _, T in cell.geometry_placements(cell.q_home, 0.0) if g == "jaw"]
    T_base_object = cell.T_base_object(0.0)
    for T in jaws:
        R_object_jaw = (np.linalg.inv(T_base_object) @ T)[:3, :3]
        yaw = np.degrees(np.arctan2(R_object_jaw[1, 0], R_object_jaw[0, 0])) % 360.0
        assert yaw == pytest.approx(placement.yaw_deg % 180.0, abs=1e-6) or yaw == pytest.approx(
            placement.yaw_deg, abs=1e-6
        )
    assert cell.is_valid(cell.q_home, 0.0) and cell.is_valid(cell.q_home, 137.0)


def test_jaws_turned_with_the_part_hold_it_exactly_as_the_nominal_jaws_do(make):
    env = make()
    env.reset(seed=0, options={"motor_index": 2})
    nominal = _distance(env.unwrapped.cell, "jaw", "object")
    env.reset(seed=0, options={"motor_index": 2, "placement": Placement(yaw_deg=71.0)})
    assert _distance(env.unwrapped.cell, "jaw", "object") == pytest.approx(nominal, abs=1e-6)


def test_the_look_at_centre_ceiling_and_body_follow_the_placement(make):
    env = make()
    u = env.unwrapped
    _, nominal = env.reset(seed=0, options={"motor_index": 3})
    nominal_centre, nominal_key = u.assets.p_object_centre.copy(), u.assets.coverable.copy()
    nominal_points = u.assets.coverage.points.copy()
    _, standing = env.reset(seed=0, options={"motor_index": 3, "placement": STANDING})
    mesh = u.assets.mesh
    # standing, the part's height is its length: the look-at centre rises with it
    assert u.assets.p_object_centre[2] == pytest.approx(mesh.bounds[1, 2] / 2)
    assert u.assets.p_object_centre[2] != pytest.approx(nominal_centre[2], abs=1e-3)
    assert np.array_equal(u.cell.object_body.bounds, mesh.bounds)
    # the same samples on the part (same seed), moved with it; their ceiling is its own
    assert len(u.assets.coverage.points) == len(nominal_points)
    assert standing["ceiling_pct"] != nominal["ceiling_pct"]
    assert not np.array_equal(u.assets.coverable, nominal_key)
    ceilings = list(u.motors.ceiling_dir.glob("*.npy"))
    assert len(ceilings) >= 2  # one cache file per placement


def test_the_cloud_of_a_turned_part_lies_on_the_turned_part(make):
    """What the scanner measures is the placed part (what a cell controller sends the service)."""
    env = make()
    u = env.unwrapped
    env.reset(seed=0, options={"motor_index": 0, "placement": TURNED})
    env.step(u.mapper.to_action(View(90.0, 45.0, 0.6, 0.0), u.ranges))
    cloud = u.cloud()[:: max(1, len(u.cloud()) // 300)]
    on_placed = _distance_to_surface(u.assets.mesh, cloud)
    on_written = _distance_to_surface(u.motors.mesh(0), cloud)
    assert np.median(on_placed) < 2e-3 < 5 * 2e-3 < np.median(on_written)


def test_env_with_a_placement_pickles_mid_episode(make):
    env = make(placement="random")
    env.reset(seed=5, options={"motor_index": 1})
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    assert clone.placement == env.unwrapped.placement
    assert np.array_equal(clone.assets.coverable, env.unwrapped.assets.coverable)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"offset_m": 0.05}, "offset_m"),
        ({"pose": "upside_down"}, "pose"),
        ({"yaw_deg": float("nan")}, "yaw_deg"),
    ],
)
def test_bad_placements_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Placement(**kwargs)


def test_bad_placement_arguments_are_refused_by_the_env(motor_dir):
    from agents.env import InspectEnv

    with pytest.raises(ValueError, match="placement"):
        InspectEnv(motors=str(motor_dir), split="all", placement="sideways")
    env = InspectEnv(motors=str(motor_dir), split="all", n_samples=4000)
    with pytest.raises(ValueError, match="placement"):
        env.reset(options={"placement": "turned"})
    assert NOMINAL.is_nominal and not TURNED.is_nominal


@pytest.mark.parametrize("pose", ["side", "standing"])
def test_an_unturned_ceiling_is_the_yaw_zero_ones_and_close_to_the_exact_one(make, pose):
    """ceiling="unturned" takes a turned part's ceiling from the same part at yaw 0 (one per part
    and pose); it differs from the exact ceiling only where the unturned plate and table grid
    change what is seen: a few samples, measured here."""
    exact, unturned = make(), make(ceiling="unturned")
    u, v = exact.unwrapped, unturned.unwrapped
    options = {"motor_index": 2, "placement": Placement(yaw_deg=0.0, pose=pose)}
    exact.reset(seed=0, options=options)
    at_zero = u.assets.coverable.copy()
    differing = []
    for yaw in (37.0, 200.0):
        options["placement"] = Placement(yaw_deg=yaw, pose=pose)
        exact.reset(seed=0, options=options)
        unturned.reset(seed=0, options=options)
        assert np.array_equal(v.assets.coverable, at_zero)
        assert np.array_equal(v.assets.coverage.points, u.assets.coverage.points)
        differing.append(np.mean(u.assets.coverable != v.assets.coverable))
    assert max(differing) < 0.005, differing  # measured: 0 to 0.05 % of the samples
