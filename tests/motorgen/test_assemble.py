import manifold3d
import numpy as np
import pytest
from trimesh.ray.ray_pyembree import RayMeshIntersector

from motorgen.assemble import build, build_motor, part_mesh
from motorgen.params import MotorParams
from motorgen.parts.pinion import gear_outline
from motorgen.sampling import sample
from motorgen.spec import COMPONENTS, pinion_tip_diameter

SEEDS = range(50)


@pytest.fixture(scope="module")
def motors():
    return {seed: (sample(seed), build_motor(sample(seed))) for seed in SEEDS}


def test_fifty_motors_are_each_one_watertight_solid_with_positive_volume(motors):
    for seed, (_, motor) in motors.items():
        mesh = motor.mesh
        assert mesh.is_watertight, seed
        assert mesh.is_volume, seed
        assert mesh.body_count == 1, seed
        assert mesh.volume > 0, seed


def test_the_union_volume_lies_between_the_largest_part_and_the_sum_of_parts(motors):
    for seed, (_, motor) in motors.items():
        volumes = [p.volume() for p in motor.parts.values()]
        assert max(volumes) < motor.mesh.volume < sum(volumes), seed


def test_motors_lie_in_the_fixture_pose(motors):
    for seed, (params, motor) in motors.items():
        lo, hi = motor.mesh.bounds
        assert lo[2] == pytest.approx(0.0, abs=1e-4), seed
        assert lo[0] == pytest.approx(-hi[0], abs=1e-4), seed
        housing = np.asarray(motor.parts["housing"].bounding_box())
        assert (housing[1] + housing[4]) / 2 == pytest.approx(0.0, abs=1e-3), seed  # y on axis
        assert hi[0] - lo[0] > params.housing_length + params.nose_length, seed


def test_the_solenoid_sits_on_top_and_the_pinion_points_to_plus_x(motors):
    for seed, (_, motor) in motors.items():
        box = {n: np.asarray(p.bounding_box()) for n, p in motor.parts.items()}
        assert box["solenoid"][5] == pytest.approx(motor.mesh.bounds[1][2], abs=1e-3), seed
        assert box["solenoid"][2] > box["housing"][2] + 0.5 * (
            box["housing"][5] - box["housing"][2]
        )
        assert box["pinion"][0] > box["housing"][3], seed
        assert box["terminals"][0] < box["solenoid"][0], seed


def test_every_face_carries_one_of_the_nine_component_labels(motors):
    for seed, (_, motor) in motors.items():
        assert motor.labels.shape == (len(motor.mesh.faces),), seed
        assert set(np.unique(motor.labels)) == set(range(len(COMPONENTS))), seed


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_each_part_alone_is_a_valid_volume(seed):
    for name, solid in build_motor(sample(seed)).parts.items():
        mesh = part_mesh(solid)
        assert solid.status() == manifold3d.Error.NoError, name
        assert mesh.is_volume, name
        assert mesh.volume > 0, name


def test_the_pinion_outline_has_one_tip_per_tooth_at_the_tip_radius():
    params = MotorParams.default()
    outline = gear_outline(params.pinion_teeth, params.pinion_module)
    radii = np.linalg.norm(outline, axis=1)
    r_tip = pinion_tip_diameter(params) / 2
    assert radii.max() == pytest.approx(r_tip)
    assert np.sum(np.isclose(radii, r_tip)) == 2 * params.pinion_teeth  # two tip corners each


def test_the_pinion_gear_sits_inside_the_nose_without_touching_it():
    params = MotorParams.default()
    motor = build_motor(params)
    front = np.asarray(motor.parts["pinion"].bounding_box())[3]
    gear_zone = manifold3d.Manifold.cube((params.pinion_length - 0.5, 1000, 1000)).translate(
        (front - params.pinion_length + 0.5, -500, -500)
    )
    gear = motor.parts["pinion"] ^ gear_zone
    assert gear.volume() > 0
    assert (gear ^ motor.parts["nose"]).volume() == pytest.approx(0.0, abs=1e-6)
    nose_box = np.asarray(motor.parts["nose"].bounding_box())
    assert nose_box[0] < front - params.pinion_length and front < nose_box[3]


def test_build_returns_the_same_vertices_for_the_same_parameters():
    a, b = build(sample(9)), build(sample(9))
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)


def test_the_pinion_shows_through_the_side_window_of_the_nose():
    params = MotorParams.default()
    motor = build_motor(params)
    pinion = np.asarray(motor.parts["pinion"].bounding_box())
    x_mid = (pinion[0] + pinion[3]) / 2
    z_axis = (pinion[2] + pinion[5]) / 2
    intersector = RayMeshIntersector(motor.mesh)
    origins = np.array([[x_mid, -300.0, z_axis], [x_mid, 0.0, -300.0]])
    directions = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # through the window; from below
    first = intersector.intersects_first(origins, directions)
    assert motor.labels[first[0]] == COMPONENTS.index("pinion")
    assert motor.labels[first[1]] != COMPONENTS.index("pinion")
