"""Assembly: the 9 parts -> one solid in the object frame, as a trimesh with per-face labels.

Object frame (fixture pose): motor axis along +x with the pinion toward +x, y = 0 on the motor
axis, z up with z = 0 at the lowest point of the solid, x = 0 at the centre of its x-extent; the
solenoid sits on top (+z). Units: millimetres.
"""

from __future__ import annotations

from typing import NamedTuple

import manifold3d
import numpy as np
import trimesh

from motorgen.errors import GeometryError
from motorgen.params import MotorParams
from motorgen.parts import BUILDERS
from motorgen.spec import COMPONENTS


class Motor(NamedTuple):
    """A built motor in the object frame.

    Attributes:
        mesh: The single watertight solid [mm].
        labels: Per-face component index into :data:`motorgen.spec.COMPONENTS` (uint8).
        parts: Component name -> that part alone, moved into the same object frame [mm].
        p_object_origin_M: Where the object-frame origin lies in the motor frame ``M`` [mm].
    """

    mesh: trimesh.Trimesh
    labels: np.ndarray
    parts: dict[str, manifold3d.Manifold]
    p_object_origin_M: np.ndarray  # noqa: N815  (frame-name style: a point in frame M)


def _to_trimesh(solid: manifold3d.Manifold) -> tuple[trimesh.Trimesh, manifold3d.Mesh]:
    mesh = solid.to_mesh()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(vertices, faces, process=False), mesh


def _face_labels(mesh: manifold3d.Mesh, id_to_label: dict[int, int]) -> np.ndarray:
    run_index = np.asarray(mesh.run_index, dtype=np.int64) // 3
    run_ids = np.asarray(mesh.run_original_id, dtype=np.int64)
    labels = np.empty(run_index[-1], dtype=np.uint8)
    for start, stop, oid in zip(run_index[:-1], run_index[1:], run_ids, strict=True):
        labels[start:stop] = id_to_label[int(oid)]
    return labels


def build_motor(params: MotorParams) -> Motor:
    """Build all parts, fuse them and move the result into the object frame.

    Args:
        params: The motor.

    Returns:
        The motor with its labels and its parts.

    Raises:
        GeometryError: The union is not one closed solid (a bug in a part builder).
    """
    parts_M = {name: BUILDERS[name](params).as_original() for name in COMPONENTS}
    id_to_label = {solid.original_id(): i for i, solid in enumerate(parts_M.values())}
    union_M = manifold3d.Manifold.batch_boolean(list(parts_M.values()), manifold3d.OpType.Add)
    box = np.asarray(union_M.bounding_box())
    lo, hi = box[:3], box[3:]
    p_origin_M = np.array([(lo[0] + hi[0]) / 2, 0.0, lo[2]])
    shift = tuple(float(v) for v in -p_origin_M)
    union = union_M.translate(shift)
    if union.status() != manifold3d.Error.NoError or len(union.decompose()) != 1:
        raise GeometryError(f"motor {params} is not one closed solid")
    mesh, raw = _to_trimesh(union)
    return Motor(
        mesh=mesh,
        labels=_face_labels(raw, id_to_label),
        parts={name: solid.translate(shift) for name, solid in parts_M.items()},
        p_object_origin_M=p_origin_M,
    )


def build(params: MotorParams) -> trimesh.Trimesh:
    """The motor as one watertight solid in the object frame [mm].

    Args:
        params: The motor.

    Returns:
        The mesh (vertices as manifold3d produced them; no merging or reordering).
    """
    return build_motor(params).mesh


def part_mesh(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    """A part (or any manifold) as a trimesh [mm]."""
    return _to_trimesh(solid)[0]
