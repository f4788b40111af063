"""Commutator end cap: a stepped, rounded cap at the rear (-x) with a bearing hub."""

import math

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import OVERLAP_MM, revolve_x
from motorgen.spec import HUB_RADIUS_RATIO

HUB_LENGTH_MM = 5.0
STEP_FRACTION = 0.3  # the full-diameter collar covers this fraction of the cap length
ARC_POINTS = 6


def build(params: MotorParams) -> manifold3d.Manifold:
    """The end cap from ``-end_cap_length`` to the yoke, plus the hub behind it.

    Args:
        params: The motor.

    Returns:
        The end cap in the motor frame ``M`` [mm].
    """
    r_collar = params.housing_diameter / 2 - 0.5
    r_cap = params.housing_diameter / 2 * params.end_cap_ratio
    rnd = params.end_cap_rounding
    x_rear = layout(params).x_cap_rear
    x_step = STEP_FRACTION * x_rear
    r_hub = HUB_RADIUS_RATIO * params.housing_diameter / 2
    arc = [
        (x_rear + rnd - rnd * math.sin(t), r_cap - rnd + rnd * math.cos(t))
        for t in [math.pi / 2 * i / ARC_POINTS for i in range(ARC_POINTS + 1)]
    ]
    profile = [
        (OVERLAP_MM, 0.0),
        (OVERLAP_MM, r_collar),
        (x_step, r_collar),
        (x_step - 1.5, r_cap),
        *arc,
        (x_rear, r_hub),
        (x_rear - HUB_LENGTH_MM, r_hub),
        (x_rear - HUB_LENGTH_MM, 0.0),
    ]
    return revolve_x(profile, r_collar)
