"""Axial stations and heights shared by the parts, in the motor frame ``M`` [mm]."""

from __future__ import annotations

from typing import NamedTuple

from motorgen.params import MotorParams
from motorgen.spec import SOLENOID_CAP_RATIO, SOLENOID_EMBED_RATIO


class Layout(NamedTuple):
    """Where the parts sit along the axis (x) and the solenoid height (z), in frame ``M`` [mm]."""

    x_cap_rear: float  # rear face of the end cap
    x_yoke_front: float  # front end of the yoke = rear face of the flange
    x_flange_front: float  # front face of the flange = base of the nose
    x_nose_tip: float  # open front end of the nose
    x_solenoid_rear: float  # rear end of the solenoid can = front of its cap
    x_solenoid_cap_rear: float  # rear face of the solenoid cap (terminal face)
    z_solenoid: float  # height of the solenoid axis above the motor axis
    r_solenoid_cap: float  # radius of the solenoid cap


def layout(p: MotorParams) -> Layout:
    """The stations of one motor."""
    x_flange_front = p.housing_length + p.flange_thickness
    x_solenoid_rear = x_flange_front - p.solenoid_length
    r_solenoid = p.solenoid_diameter / 2
    return Layout(
        x_cap_rear=-p.end_cap_length,
        x_yoke_front=p.housing_length,
        x_flange_front=x_flange_front,
        x_nose_tip=x_flange_front + p.nose_length,
        x_solenoid_rear=x_solenoid_rear,
        x_solenoid_cap_rear=x_solenoid_rear - p.solenoid_cap_length,
        z_solenoid=p.housing_diameter / 2 + r_solenoid * (1 - SOLENOID_EMBED_RATIO),
        r_solenoid_cap=r_solenoid * SOLENOID_CAP_RATIO,
    )
