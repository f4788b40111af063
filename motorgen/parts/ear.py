"""Mounting ear: a horizontal plate with a rounded tip and a bolt hole, on the -y side of the yoke.

Derived sizes: hole diameter = 0.3 * ear_length + 2 mm, plate width (along x) = 2 * hole + 8 mm.
"""

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._shapes import circle

ROOT_DEPTH_RATIO = 0.6  # the plate starts this far inside the yoke / housing radius
REAR_GAP_MM = 4.0  # distance of the plate from the rear end of the yoke
SIDE_EDGE_MM = 3.0


def hole_diameter(params: MotorParams) -> float:
    """Diameter of the ear's bolt hole [mm]."""
    return 0.3 * params.ear_length + 2.0


def build(params: MotorParams) -> manifold3d.Manifold:
    """The ear at axis height (z = 0 in frame M), reaching ``ear_length`` past the yoke toward -y.

    Args:
        params: The motor.

    Returns:
        The ear in the motor frame ``M`` [mm].
    """
    r_h = params.housing_diameter / 2
    hole = hole_diameter(params)
    width = 2 * hole + 8.0
    x_mid = REAR_GAP_MM + width / 2
    y_tip = -(r_h + params.ear_length) + width / 2
    y_root = -ROOT_DEPTH_RATIO * r_h
    root = manifold3d.CrossSection.square((width, y_root - y_tip)).translate(
        (x_mid - width / 2, y_tip)
    )
    tip = circle(width / 2).translate((x_mid, y_tip))
    outline = manifold3d.CrossSection.batch_hull([root, tip]) - circle(hole / 2).translate(
        (x_mid, y_tip)
    )
    t = params.ear_thickness
    n_div = max(0, round(t / SIDE_EDGE_MM) - 1)
    return outline.extrude(t, n_divisions=n_div).translate((0.0, 0.0, -t / 2))
