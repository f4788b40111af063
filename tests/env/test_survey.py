"""The survey start: the survey scan, and its retake that shows a turned part as a nominal one."""

import numpy as np
import pytest

from agents.env.placement import NOMINAL, Placement
from agents.env.survey import SurveyStart, wrap_deg

SURVEY = (133.93, 67.5, 0.998)  # the shipped PPO policy's first view


@pytest.mark.parametrize(
    ("orientation", "lying", "turn"),
    [(90.0, True, 270.0), (200.0, True, 160.0), (-30.0, True, 30.0), (10.0, True, None),
     (355.0, True, None), (90.0, False, None)],
)  # fmt: skip
def test_the_retake_turns_the_table_back_by_the_orientation(orientation, lying, turn):
    got = SurveyStart(*SURVEY).retake_turn_deg(orientation, lying)
    assert got == (None if turn is None else pytest.approx(turn))


@pytest.mark.parametrize("bad", [(1.0, 2.0, 0.0), (np.nan, 1.0, 1.0), (1.0, 1.0, 1.0, 200.0)])
def test_bad_survey_starts_are_refused(bad):
    with pytest.raises(ValueError, match="survey"):
        SurveyStart(*bad)


def test_wrap_deg():
    assert [wrap_deg(a) for a in (0.0, 180.0, 190.0, -190.0, 720.0)] == [0.0, -180.0, -170.0,
                                                                          170.0, 0.0]  # fmt: skip


def _camera_in_part_frame(info, yaw_deg):
    """The last scan's camera position in the part's own (unturned) frame [m]."""
    c, s = np.cos(np.radians(-yaw_deg)), np.sin(np.radians(-yaw_deg))
    x, y, z = info["camera_object_m"]
    return np.array([c * x - s * y, s * x + c * y, z])


def test_a_turned_part_is_retaken_from_where_the_survey_saw_the_nominal_one(make):
    env = make(survey=SURVEY)
    _, nominal = env.reset(seed=0, options={"motor_index": 0, "placement": NOMINAL})
    assert (nominal["steps"], nominal["scans"]) == (1, 1)  # no retake: the survey was nominal
    for yaw in (90.0, 200.0):
        obs, info = env.reset(seed=0, options={"motor_index": 0, "placement": Placement(yaw)})
        assert (info["steps"], info["scans"]) == (2, 2)
        assert info["turntable_deg"] == pytest.approx(-yaw % 360.0)
        np.testing.assert_allclose(
            _camera_in_part_frame(info, yaw), _camera_in_part_frame(nominal, 0.0), atol=1e-6
        )
        assert info["coverage"] > nominal["coverage"]  # the survey's own patch counts too
        assert obs["progress"].tolist() == pytest.approx([0.2, 0.2])


def test_a_standing_part_and_a_slightly_turned_one_are_not_retaken(make):
    env = make(survey=SURVEY)
    for placement in (Placement(90.0, pose="standing"), Placement(15.0)):
        _, info = env.reset(seed=0, options={"motor_index": 0, "placement": placement})
        assert (info["steps"], info["scans"]) == (1, 1)


def test_the_yaw_noise_is_seeded(make):
    env = make(survey=SURVEY, survey_yaw_noise_deg=10.0)
    angles = []
    for seed in (3, 3, 4):
        _, info = env.reset(seed=seed, options={"motor_index": 0, "placement": Placement(90.0)})
        angles.append(info["turntable_deg"])
    assert angles[0] == angles[1] != angles[2]
    assert abs(wrap_deg(angles[0] - 270.0)) < 40.0


def _nearest_mm(a, b):
    from scipy.spatial import cKDTree

    return 1000 * 0.2 * float(np.mean(cKDTree(b).query(a)[0]))  # observation units -> mm


def test_the_canonical_observation_is_the_nominal_episode_without_the_survey(make):
    env = make(survey=SURVEY)
    u = env.unwrapped
    nominal, _ = env.reset(seed=0, options={"motor_index": 0, "placement": NOMINAL})
    same = u.canonical_observation()  # no retake: another sample of the observation's cloud
    np.testing.assert_array_equal(same["progress"], nominal["progress"])
    floor = _nearest_mm(same["cloud"], nominal["cloud"])  # two samples of one cloud
    whole, _ = env.reset(seed=0, options={"motor_index": 0, "placement": Placement(200.0)})
    canonical = u.canonical_observation()
    np.testing.assert_allclose(canonical["progress"], nominal["progress"])
    # the retake shows the turned part as the survey showed the nominal one (in the
    # table-aligned frame); the whole cloud holds the survey's other side too
    assert _nearest_mm(canonical["cloud"], nominal["cloud"]) < 1.3 * floor
    assert _nearest_mm(whole["cloud"], nominal["cloud"]) > 3 * floor
