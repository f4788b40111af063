"""Solenoid terminals: two main studs and the switch stud, each a hex nut on a threaded stud."""

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._layout import layout
from motorgen.parts._shapes import OVERLAP_MM, hexagon, prism_x, revolve_x
from motorgen.spec import BOLT_HEAD_RADIUS_RATIO, TERMINAL_OFFSET_RATIO

NUT_HEIGHT_RATIO = 0.8  # nut height / thread diameter
THREAD_DEPTH_RATIO = 0.1  # thread groove depth / thread diameter
SWITCH_STUD_RATIO = 0.6  # switch stud size / main stud size
SWITCH_DROP_RATIO = 0.6  # switch stud below the solenoid axis / cap radius


def _stud(x_face: float, y: float, z: float, d: float, length: float) -> manifold3d.Manifold:
    """A hex nut on the face at ``x_face`` and a ring-threaded stud pointing to -x [mm]."""
    nut_h = NUT_HEIGHT_RATIO * d
    nut = prism_x(
        hexagon(BOLT_HEAD_RADIUS_RATIO * d).translate((y, z)),
        x_face - nut_h,
        nut_h + OVERLAP_MM,
        nut_h,
    )
    r_major = d / 2
    r_minor = r_major - THREAD_DEPTH_RATIO * d
    pitch = max(1.0, d / 6)
    x_start = x_face - nut_h + OVERLAP_MM
    # first groove a quarter pitch clear of the nut face: no thread vertex on that plane
    x_thread = x_face - nut_h - pitch / 4
    x_end = x_face - length
    rings = int((x_thread - x_end - pitch) / pitch)
    profile = [(x_start, 0.0), (x_start, r_major), (x_thread, r_major)]
    for i in range(rings):
        x = x_thread - (i + 0.5) * pitch
        profile += [(x, r_minor), (x - pitch / 2, r_major)]
    profile += [(x_end + 0.1 * d, r_major), (x_end, r_major - 0.1 * d), (x_end, 0.0)]
    thread = revolve_x(profile, r_major).translate((0.0, y, z))
    return nut + thread


def build(params: MotorParams) -> manifold3d.Manifold:
    """The three terminals on the solenoid cap face, pointing to -x.

    Args:
        params: The motor.

    Returns:
        The terminals (three bodies) in the motor frame ``M`` [mm].
    """
    lay = layout(params)
    d, length = params.terminal_stud_diameter, params.terminal_stud_length
    offset = TERMINAL_OFFSET_RATIO * lay.r_solenoid_cap
    x_face, z = lay.x_solenoid_cap_rear, lay.z_solenoid
    studs = [
        _stud(x_face, -offset, z, d, length),
        _stud(x_face, offset, z, d, length),
        _stud(
            x_face,
            0.0,
            z - SWITCH_DROP_RATIO * lay.r_solenoid_cap,
            SWITCH_STUD_RATIO * d,
            SWITCH_STUD_RATIO * length + 2.0,
        ),
    ]
    return manifold3d.Manifold.batch_boolean(studs, manifold3d.OpType.Add)
