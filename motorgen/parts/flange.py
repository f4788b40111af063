"""Drive-end flange: a chamfered disc with 2 or 3 axial mounting holes."""

import math

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import circle, prism_x, revolve_x

CHAMFER_MM = 1.5
# Hole positions about the axis, from +y toward +z; none under the solenoid on top.
HOLE_ANGLES_DEG: dict[int, tuple[float, ...]] = {2: (0.0, 180.0), 3: (30.0, 150.0, 270.0)}


def build(params: MotorParams) -> manifold3d.Manifold:
    """The flange between the yoke and the nose.

    Args:
        params: The motor.

    Returns:
        The flange in the motor frame ``M`` [mm].
    """
    lay = layout(params)
    x0, x1 = lay.x_yoke_front, lay.x_flange_front
    r = params.flange_diameter / 2
    c = CHAMFER_MM
    disc = revolve_x([(x0, 0.0), (x0, r - c), (x0 + c, r), (x1 - c, r), (x1, r - c), (x1, 0.0)], r)
    r_bc = params.flange_bolt_circle_diameter / 2
    holes = [
        prism_x(
            circle(params.flange_hole_diameter / 2).translate(
                (r_bc * math.cos(math.radians(a)), r_bc * math.sin(math.radians(a)))
            ),
            x0 - 1.0,
            x1 - x0 + 2.0,
            x1 - x0 + 2.0,
        )
        for a in HOLE_ANGLES_DEG[params.flange_hole_count]
    ]
    return disc - manifold3d.Manifold.batch_boolean(holes, manifold3d.OpType.Add)
