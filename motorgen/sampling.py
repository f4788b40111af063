"""Seeded sampling of plausible motors.

Strategy (repair by construction, then reject as a safety net): parameters are drawn uniformly in
spec order. A parameter that takes part in a relation is drawn from its spec range intersected
with the interval the relations leave open given the parameters drawn before it
(:data:`_CONDITIONAL_BOUNDS`). Values are snapped inward to a grid (0.1 mm, 0.01, 1 deg, whole
counts) so the manifest stays readable. If an interval is empty, or the finished set still
violates a relation, the whole motor is drawn again from the same generator. The same seed always
gives the same parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from motorgen.errors import ParameterError, SamplingError
from motorgen.params import MotorParams
from motorgen.spec import (
    BOLT_HEAD_RADIUS_RATIO,
    HUB_RADIUS_RATIO,
    PARAMETERS,
    PINION_CLEARANCE_MM,
    SOLENOID_CAP_RATIO,
    TERMINAL_OFFSET_RATIO,
    ParamSpec,
)

MAX_ATTEMPTS = 200
_GRID = {"mm": 0.1, "-": 0.01, "deg": 1.0, "count": 1.0}
_MIN_PINION_MODULE = 2.1
_MIN_PINION_TEETH = 9
_MIN_RECESS = 2.0
_MIN_SOLENOID_CAP = 8.0

Bounds = tuple[float, float]
Values = dict[str, float]


def _flat_radius(v: Values) -> float:
    return v["housing_diameter"] / 2 * v["end_cap_ratio"] - v["end_cap_rounding"]


def _hub_radius(v: Values) -> float:
    return HUB_RADIUS_RATIO * v["housing_diameter"] / 2


def _bolt_diameter(v: Values) -> Bounds:
    return -math.inf, (_flat_radius(v) - _hub_radius(v) - 2) / (2 * BOLT_HEAD_RADIUS_RATIO)


def _bolt_circle(v: Values) -> Bounds:
    r_head = BOLT_HEAD_RADIUS_RATIO * v["through_bolt_diameter"]
    return 2 * (_hub_radius(v) + 1 + r_head), 2 * (_flat_radius(v) - 1 - r_head)


def _flange_diameter(v: Values) -> Bounds:
    return v["housing_diameter"] + 2 * 8 + 10, math.inf


def _flange_hole(v: Values) -> Bounds:
    return -math.inf, (v["flange_diameter"] - v["housing_diameter"] - 10) / 2


def _flange_bolt_circle(v: Values) -> Bounds:
    hole = v["flange_hole_diameter"]
    return v["housing_diameter"] + 4 + hole, v["flange_diameter"] - 6 - hole


def _nose_base(v: Values) -> Bounds:
    return -math.inf, v["housing_diameter"]


def _min_bore() -> float:
    return _MIN_PINION_MODULE * (_MIN_PINION_TEETH + 2) + 2 * PINION_CLEARANCE_MM


def _nose_tip_ratio(v: Values) -> Bounds:
    return (_min_bore() + 2 * 3) / v["nose_base_diameter"], math.inf


def _bore(v: Values) -> float:
    return v["nose_base_diameter"] * v["nose_tip_ratio"] - 2 * v["nose_wall_thickness"]


def _nose_wall(v: Values) -> Bounds:
    return -math.inf, (v["nose_base_diameter"] * v["nose_tip_ratio"] - _min_bore()) / 2


def _pinion_teeth(v: Values) -> Bounds:
    return -math.inf, (_bore(v) - 2 * PINION_CLEARANCE_MM) / _MIN_PINION_MODULE - 2


def _pinion_module(v: Values) -> Bounds:
    return -math.inf, (_bore(v) - 2 * PINION_CLEARANCE_MM) / (v["pinion_teeth"] + 2)


def _pinion_length(v: Values) -> Bounds:
    return -math.inf, v["nose_length"] - v["nose_wall_thickness"] - 6 - _MIN_RECESS


def _pinion_recess(v: Values) -> Bounds:
    return -math.inf, v["nose_length"] - v["nose_wall_thickness"] - 6 - v["pinion_length"]


def _solenoid_diameter(v: Values) -> Bounds:
    return -math.inf, 0.7 * v["housing_diameter"]


def _solenoid_length(v: Values) -> Bounds:
    t = v["flange_thickness"]
    return t + 25, v["housing_length"] + t - _MIN_SOLENOID_CAP


def _solenoid_cap(v: Values) -> Bounds:
    return -math.inf, v["housing_length"] + v["flange_thickness"] - v["solenoid_length"]


def _terminal_stud(v: Values) -> Bounds:
    r_cap = v["solenoid_diameter"] / 2 * SOLENOID_CAP_RATIO
    r_nut = min(TERMINAL_OFFSET_RATIO * r_cap - 1, (1 - TERMINAL_OFFSET_RATIO) * r_cap - 1)
    return -math.inf, r_nut / BOLT_HEAD_RADIUS_RATIO


_CONDITIONAL_BOUNDS: dict[str, Callable[[Values], Bounds]] = {
    "through_bolt_diameter": _bolt_diameter,
    "through_bolt_circle_diameter": _bolt_circle,
    "flange_diameter": _flange_diameter,
    "flange_hole_diameter": _flange_hole,
    "flange_bolt_circle_diameter": _flange_bolt_circle,
    "nose_base_diameter": _nose_base,
    "nose_tip_ratio": _nose_tip_ratio,
    "nose_wall_thickness": _nose_wall,
    "pinion_teeth": _pinion_teeth,
    "pinion_module": _pinion_module,
    "pinion_length": _pinion_length,
    "pinion_recess": _pinion_recess,
    "solenoid_diameter": _solenoid_diameter,
    "solenoid_length": _solenoid_length,
    "solenoid_cap_length": _solenoid_cap,
    "terminal_stud_diameter": _terminal_stud,
}


def _draw(spec: ParamSpec, bounds: Bounds, rng: np.random.Generator) -> float | None:
    """One value on the spec grid inside ``bounds`` and the spec range; None if there is none."""
    step = _GRID[spec.unit]
    lo = math.ceil(max(spec.min, bounds[0]) / step - 1e-9)
    hi = math.floor(min(spec.max, bounds[1]) / step + 1e-9)
    if lo > hi:
        return None
    k = int(rng.integers(lo, hi + 1))
    return k if spec.integer else round(k * step, 6)


def _draw_all(rng: np.random.Generator) -> Values | None:
    values: Values = {}
    for spec in PARAMETERS:
        bound_fn = _CONDITIONAL_BOUNDS.get(spec.name)
        value = _draw(spec, bound_fn(values) if bound_fn else (-math.inf, math.inf), rng)
        if value is None:
            return None
        values[spec.name] = value
    return values


def sample(seed: int) -> MotorParams:
    """Draw one plausible motor.

    Args:
        seed: Seed of ``numpy.random.default_rng``; a non-negative integer.

    Returns:
        Parameters inside every range and satisfying every relation.

    Raises:
        ParameterError: The seed is not a non-negative integer.
        SamplingError: No valid set within :data:`MAX_ATTEMPTS` draws (not seen in practice).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    for _ in range(MAX_ATTEMPTS):
        values = _draw_all(rng)
        if values is None:
            continue
        try:
            return MotorParams.from_dict(values)
        except ParameterError:
            continue
    raise SamplingError(f"no plausible motor in {MAX_ATTEMPTS} draws for seed {seed}")


def motor_seed(run_seed: int, index: int) -> int:
    """Seed of motor ``index`` in a run, derived from the run seed alone (order-independent).

    Args:
        run_seed: The run's seed (``motorgen --seed``).
        index: The motor's index in the run, from 0.

    Returns:
        A 32-bit seed.
    """
    return int(np.random.SeedSequence([run_seed, index]).generate_state(1)[0])
