import dataclasses
import math

import pytest

from motorgen.errors import ParameterError, RelationError
from motorgen.params import MotorParams


def _with(**changes):
    return MotorParams.from_dict({**MotorParams.default().to_dict(), **changes})


def test_an_out_of_range_value_raises_naming_the_parameter_its_value_and_its_range():
    with pytest.raises(ParameterError, match=r"housing_diameter = 200 mm .*\[70, 110\]"):
        _with(housing_diameter=200)


@pytest.mark.parametrize("value", [math.nan, math.inf, "90"])
def test_a_non_finite_or_non_numeric_value_raises_naming_the_parameter(value):
    with pytest.raises(ParameterError, match="housing_diameter"):
        _with(housing_diameter=value)


def test_a_fractional_tooth_count_raises_naming_the_parameter():
    with pytest.raises(ParameterError, match=r"pinion_teeth = 10\.5"):
        _with(pinion_teeth=10.5)


def test_a_pinion_too_big_for_the_nose_raises_naming_the_relation():
    with pytest.raises(RelationError, match="pinion_fits_inside_nose"):
        _with(nose_base_diameter=55, nose_tip_ratio=0.65, nose_wall_thickness=6, pinion_teeth=13)


def test_a_flange_narrower_than_the_housing_raises_naming_the_relation():
    with pytest.raises(RelationError, match="flange_wider_than_housing"):
        _with(housing_diameter=110, flange_diameter=110)


def test_missing_and_unknown_names_are_reported():
    values = MotorParams.default().to_dict()
    del values["ear_length"]
    values["ear_lenght"] = 20
    with pytest.raises(ParameterError, match=r"missing parameters \['ear_length'\].*ear_lenght"):
        MotorParams.from_dict(values)


def test_params_are_immutable_and_round_trip_through_a_dict():
    params = MotorParams.default()
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.housing_diameter = 80  # type: ignore[misc]
    assert MotorParams.from_dict(params.to_dict()) == params
