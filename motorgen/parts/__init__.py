"""The 9 motor components, one module each, each with ``build(params) -> Manifold``.

All parts are built in the motor frame ``M``: the motor axis is the x axis (drive end toward +x),
the origin is the centre of the yoke's rear face. :mod:`motorgen.assemble` moves them into the
object frame.
"""

from collections.abc import Callable

import manifold3d

from motorgen.params import MotorParams
from motorgen.parts import (
    ear,
    end_cap,
    flange,
    housing,
    nose,
    pinion,
    solenoid,
    terminals,
    through_bolts,
)
from motorgen.spec import COMPONENTS

BUILDERS: dict[str, Callable[[MotorParams], manifold3d.Manifold]] = {
    "housing": housing.build,
    "end_cap": end_cap.build,
    "flange": flange.build,
    "nose": nose.build,
    "pinion": pinion.build,
    "solenoid": solenoid.build,
    "terminals": terminals.build,
    "through_bolts": through_bolts.build,
    "ear": ear.build,
}
assert tuple(BUILDERS) == COMPONENTS

__all__ = ["BUILDERS"]
