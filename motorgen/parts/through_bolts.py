"""Through-bolts: two hex heads with thread ends on the rear face of the end cap."""

import math

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import OVERLAP_MM, circle, hexagon, prism_x
from motorgen.spec import BOLT_HEAD_RADIUS_RATIO

ANGLES_DEG = (60.0, 240.0)  # bolt positions about the axis, from +y toward +z
HEAD_HEIGHT_RATIO = 0.7  # head height / thread diameter
THREAD_END_RATIO = 0.4  # protruding thread end / thread diameter


def build(params: MotorParams) -> manifold3d.Manifold:
    """Both bolt heads, sunk ``OVERLAP_MM`` into the end cap.

    Args:
        params: The motor.

    Returns:
        The two bolts (two bodies) in the motor frame ``M`` [mm].
    """
    d = params.through_bolt_diameter
    r_circle = params.through_bolt_circle_diameter / 2
    x_face = layout(params).x_cap_rear
    head_h = HEAD_HEIGHT_RATIO * d
    bolts = []
    for angle in ANGLES_DEG:
        yz = (r_circle * math.cos(math.radians(angle)), r_circle * math.sin(math.radians(angle)))
        head = hexagon(BOLT_HEAD_RADIUS_RATIO * d).translate(yz)
        end = circle(d / 2).translate(yz)
        bolts.append(prism_x(head, x_face - head_h, head_h + OVERLAP_MM, head_h))
        bolts.append(
            prism_x(end, x_face - head_h - THREAD_END_RATIO * d, THREAD_END_RATIO * d + 0.5, d)
        )
    return manifold3d.Manifold.batch_boolean(bolts, manifold3d.OpType.Add)
