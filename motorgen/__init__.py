"""motorgen: a parametric starter-motor generator (9 components, 28 parameters, manifold3d CSG).

Quick use::

    import motorgen
    params = motorgen.sample(seed=7)   # MotorParams, inside every range and relation
    mesh = motorgen.build(params)      # trimesh.Trimesh, one watertight solid [mm], object frame
"""

from motorgen.assemble import Motor, build, build_motor
from motorgen.errors import (
    GeometryError,
    MotorgenError,
    ParameterError,
    RelationError,
    SamplingError,
)
from motorgen.params import MotorParams
from motorgen.sampling import motor_seed, sample
from motorgen.spec import COMPONENTS, PARAMETERS, RELATIONS, ParamSpec, Relation, describe

__all__ = [
    "COMPONENTS",
    "PARAMETERS",
    "RELATIONS",
    "GeometryError",
    "Motor",
    "MotorParams",
    "MotorgenError",
    "ParamSpec",
    "ParameterError",
    "Relation",
    "RelationError",
    "SamplingError",
    "build",
    "build_motor",
    "describe",
    "motor_seed",
    "sample",
]
