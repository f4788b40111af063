"""Gear-housing nose: a tapered, open shell with a side window through which the pinion shows."""

import math

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import OVERLAP_MM, polygon, prism_x, revolve_x

LIP_HEIGHT_MM = 1.5  # reinforcing lip at the mouth
LIP_WIDTH_MM = 4.0
STRAIGHT_FRACTION = 0.3  # cylindrical part of the nose before the taper
WINDOW_REAR_GAP_MM = 2.0  # window starts this far in front of the back wall
WINDOW_FRONT_GAP_MM = 6.0  # and ends this far behind the mouth (the lip stays a closed ring)
WINDOW_ARC_POINTS = 12


def back_wall_x(params: MotorParams) -> float:
    """Front face of the nose's back wall, where the pinion shaft starts [mm, frame M]."""
    return layout(params).x_flange_front + params.nose_wall_thickness + 2.0


def build(params: MotorParams) -> manifold3d.Manifold:
    """The nose from the flange to its open mouth, window facing -y.

    Args:
        params: The motor.

    Returns:
        The nose in the motor frame ``M`` [mm].
    """
    lay = layout(params)
    x0, x1 = lay.x_flange_front, lay.x_nose_tip
    r0 = params.nose_base_diameter / 2
    r1 = r0 * params.nose_tip_ratio
    r_bore = r1 - params.nose_wall_thickness
    x_wall = back_wall_x(params)
    profile = [
        (x0 - OVERLAP_MM, 0.0),
        (x0 - OVERLAP_MM, r0),
        (x0 + STRAIGHT_FRACTION * params.nose_length, r0),
        (x1 - LIP_WIDTH_MM, r1),
        (x1 - LIP_WIDTH_MM, r1 + LIP_HEIGHT_MM),
        (x1, r1 + LIP_HEIGHT_MM),
        (x1, r_bore),
        (x_wall, r_bore),
        (x_wall, 0.0),
    ]
    shell = revolve_x(profile, r0)
    half = math.radians(params.nose_window_angle) / 2
    reach = r0 + 5.0
    wedge = polygon(
        [(0.0, 0.0)]
        + [
            (reach * math.cos(math.pi + t), reach * math.sin(math.pi + t))
            for t in [
                -half + 2 * half * i / WINDOW_ARC_POINTS for i in range(WINDOW_ARC_POINTS + 1)
            ]
        ]
    )
    xw0 = x_wall + WINDOW_REAR_GAP_MM
    xw1 = x1 - WINDOW_FRONT_GAP_MM
    return shell - prism_x(wedge, xw0, xw1 - xw0, xw1 - xw0)
