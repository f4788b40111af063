import pytest

from motorgen.errors import ParameterError
from motorgen.sampling import motor_seed, sample
from motorgen.spec import PARAMETERS, violated_relations


def test_the_same_seed_always_gives_the_same_parameters():
    assert sample(123) == sample(123)


def test_different_seeds_give_different_motors():
    assert len({sample(s) for s in range(50)}) == 50


def test_two_hundred_sampled_motors_stay_within_every_range_and_relation():
    for seed in range(200):
        params = sample(seed)
        for spec in PARAMETERS:
            assert spec.min <= getattr(params, spec.name) <= spec.max, (seed, spec.name)
        assert violated_relations(params) == [], seed


def test_sampling_covers_both_flange_hole_counts_and_a_spread_of_housing_diameters():
    motors = [sample(s) for s in range(200)]
    assert {m.flange_hole_count for m in motors} == {2, 3}
    diameters = [m.housing_diameter for m in motors]
    assert min(diameters) < 75 and max(diameters) > 105


@pytest.mark.parametrize("seed", [-1, 1.5, "7", True])
def test_a_bad_seed_raises_naming_it(seed):
    with pytest.raises(ParameterError, match="seed"):
        sample(seed)


def test_motor_seeds_depend_only_on_run_seed_and_index_and_do_not_collide():
    assert motor_seed(0, 5) == motor_seed(0, 5)
    seeds = {motor_seed(run, i) for run in range(3) for i in range(200)}
    assert len(seeds) == 600
