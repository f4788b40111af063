"""Pinion: an involute spur gear (20 deg pressure angle) on a shaft inside the nose."""

import math

import manifold3d
import numpy as np

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import OVERLAP_MM, circle, polygon, prism_x
from motorgen.parts.nose import back_wall_x

PRESSURE_ANGLE_RAD = math.radians(20.0)
FLANK_POINTS = 4  # involute points per flank
SIDE_EDGE_MM = 2.5  # length of the side triangles along the axis
SHAFT_ROOT_RATIO = 0.6  # shaft radius / root radius


def _involute(alpha: float) -> float:
    return math.tan(alpha) - alpha


def gear_outline(teeth: int, module: float) -> np.ndarray:
    """Counter-clockwise outline of an involute spur gear, centred at the origin.

    Args:
        teeth: Number of teeth.
        module: Gear module [mm].

    Returns:
        (N, 2) points [mm]; the flank below the base circle is radial.
    """
    r_pitch = module * teeth / 2
    r_base = r_pitch * math.cos(PRESSURE_ANGLE_RAD)
    r_tip = r_pitch + module
    r_root = r_pitch - 1.25 * module
    half_pitch = math.pi / (2 * teeth) + _involute(PRESSURE_ANGLE_RAD)

    def half_width(r: float) -> float:
        return half_pitch - _involute(math.acos(min(1.0, r_base / max(r, r_base))))

    radii = [r_root, *np.linspace(max(r_root, r_base), r_tip, FLANK_POINTS)]
    points = []
    for k in range(teeth):
        centre = 2 * math.pi * k / teeth
        flank = [(r, centre - half_width(r)) for r in radii]
        points += flank + [(r, 2 * centre - a) for r, a in reversed(flank)]
        points.append((r_root, centre + math.pi / teeth))
    return np.array([(r * math.cos(a), r * math.sin(a)) for r, a in points])


def build(params: MotorParams) -> manifold3d.Manifold:
    """The gear, its front face ``pinion_recess`` behind the nose mouth, and its shaft.

    Args:
        params: The motor.

    Returns:
        The pinion in the motor frame ``M`` [mm].
    """
    teeth = int(params.pinion_teeth)
    x_front = layout(params).x_nose_tip - params.pinion_recess
    x_rear = x_front - params.pinion_length
    gear = prism_x(
        polygon(gear_outline(teeth, params.pinion_module)),
        x_rear,
        params.pinion_length,
        SIDE_EDGE_MM,
    )
    r_shaft = SHAFT_ROOT_RATIO * params.pinion_module * (teeth / 2 - 1.25)
    x_shaft = back_wall_x(params) - OVERLAP_MM
    shaft = prism_x(circle(r_shaft), x_shaft, x_rear - x_shaft + OVERLAP_MM, 4.0)
    return gear + shaft
