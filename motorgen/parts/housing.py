"""Motor housing (yoke): the main cylinder, with a raised seam band near each end."""

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts._shapes import OVERLAP_MM, revolve_x

BAND_HEIGHT_MM = 1.2  # how far the seam bands stand proud of the yoke
BAND_WIDTH_MM = 4.0


def build(params: MotorParams) -> manifold3d.Manifold:
    """The yoke from x = 0 to ``housing_length``, sinking ``OVERLAP_MM`` into its neighbours.

    Args:
        params: The motor.

    Returns:
        The yoke in the motor frame ``M`` [mm].
    """
    r = params.housing_diameter / 2
    length = params.housing_length
    rb = r + BAND_HEIGHT_MM
    w = BAND_WIDTH_MM
    profile = [
        (-OVERLAP_MM, 0.0),
        (-OVERLAP_MM, r),
        (3.0, r),
        (3.0, rb),
        (3.0 + w, rb),
        (3.0 + w, r),
        (length - 3.0 - w, r),
        (length - 3.0 - w, rb),
        (length - 3.0, rb),
        (length - 3.0, r),
        (length + OVERLAP_MM, r),
        (length + OVERLAP_MM, 0.0),
    ]
    return revolve_x(profile, rb)
