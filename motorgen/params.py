"""``MotorParams``: one validated, immutable set of the 28 motor parameters."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from motorgen.errors import ParameterError, RelationError
from motorgen.spec import (
    PARAMETER_NAMES,
    PARAMETERS,
    PARAMETERS_BY_NAME,
    is_whole,
    violated_relations,
)


@dataclass(frozen=True)
class MotorParams:
    """The 28 parameters of one starter motor; see :data:`motorgen.spec.PARAMETERS` for units,
    ranges and meanings. Construction checks every range and every relation.

    Raises:
        ParameterError: A value is not finite, out of its range, or not whole for a count.
        RelationError: The values violate a relation of :data:`motorgen.spec.RELATIONS`.
    """

    housing_diameter: float
    housing_length: float
    end_cap_length: float
    end_cap_ratio: float
    end_cap_rounding: float
    through_bolt_diameter: float
    through_bolt_circle_diameter: float
    flange_diameter: float
    flange_thickness: float
    flange_hole_count: int
    flange_hole_diameter: float
    flange_bolt_circle_diameter: float
    nose_length: float
    nose_base_diameter: float
    nose_tip_ratio: float
    nose_wall_thickness: float
    nose_window_angle: float
    pinion_teeth: int
    pinion_module: float
    pinion_length: float
    pinion_recess: float
    solenoid_diameter: float
    solenoid_length: float
    solenoid_cap_length: float
    terminal_stud_diameter: float
    terminal_stud_length: float
    ear_length: float
    ear_thickness: float

    def __post_init__(self) -> None:
        for spec in PARAMETERS:
            value = getattr(self, spec.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"{spec.name} must be a number, got {value!r}")
            if not math.isfinite(value) or not spec.min <= value <= spec.max:
                raise ParameterError(
                    f"{spec.name} = {value!r} {spec.unit} is outside its range "
                    f"[{spec.min:g}, {spec.max:g}] {spec.unit}"
                )
            if spec.integer and not is_whole(value):
                raise ParameterError(
                    f"{spec.name} = {value!r} must be a whole number "
                    f"in [{spec.min:g}, {spec.max:g}]"
                )
        bad = violated_relations(self)
        if bad:
            raise RelationError("; ".join(f"relation {r.name} violated: {r.message}" for r in bad))

    @classmethod
    def default(cls) -> MotorParams:
        """The default motor of the spec."""
        return cls.from_dict({p.name: p.default for p in PARAMETERS})

    @classmethod
    def from_dict(cls, values: dict[str, float]) -> MotorParams:
        """Build from a mapping of all 28 parameter names to values.

        Args:
            values: Parameter name -> value [unit of the spec].

        Raises:
            ParameterError: A name is missing or unknown, or a value is invalid.
        """
        missing = [n for n in PARAMETER_NAMES if n not in values]
        unknown = sorted(set(values) - set(PARAMETER_NAMES))
        if missing or unknown:
            raise ParameterError(f"missing parameters {missing}, unknown parameters {unknown}")
        typed = {
            n: int(values[n])
            if PARAMETERS_BY_NAME[n].integer and is_whole(values[n])
            else values[n]
            for n in PARAMETER_NAMES
        }
        return cls(**typed)

    def to_dict(self) -> dict[str, float]:
        """Parameter name -> value, in spec order."""
        return asdict(self)
