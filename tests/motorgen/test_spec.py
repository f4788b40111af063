import dataclasses

from motorgen.params import MotorParams
from motorgen.parts import BUILDERS
from motorgen.spec import (
    COMPONENTS,
    PARAMETER_NAMES,
    PARAMETERS,
    RELATIONS,
    describe,
    violated_relations,
)


def test_spec_has_exactly_nine_components_and_twenty_eight_parameters():
    assert len(COMPONENTS) == 9
    assert len(set(COMPONENTS)) == 9
    assert len(PARAMETERS) == 28
    assert len(set(PARAMETER_NAMES)) == 28


def test_every_component_has_a_builder_and_every_parameter_a_field():
    assert tuple(BUILDERS) == COMPONENTS
    assert tuple(f.name for f in dataclasses.fields(MotorParams)) == PARAMETER_NAMES


def test_every_parameter_has_a_unit_an_ordered_range_and_a_default_inside_it():
    for p in PARAMETERS:
        assert p.unit in {"mm", "deg", "-", "count"}, p.name
        assert p.min < p.max, p.name
        assert p.min <= p.default <= p.max, p.name
        assert p.description, p.name


def test_the_default_motor_satisfies_every_relation():
    assert violated_relations(MotorParams.default()) == []


def test_housing_diameter_range_is_the_realistic_seventy_to_one_hundred_ten_mm():
    spec = {p.name: p for p in PARAMETERS}["housing_diameter"]
    assert (spec.min, spec.max, spec.unit) == (70, 110, "mm")


def test_describe_lists_every_parameter_and_every_relation():
    text = describe()
    for name in PARAMETER_NAMES:
        assert name in text
    for relation in RELATIONS:
        assert relation.name in text and relation.message in text
