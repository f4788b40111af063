"""A shape prior's files: ``<name>.npz`` (arrays only, read with ``allow_pickle=False``: no code
runs on load) and ``<name>.json`` (the configuration, the parts and how it was built).

The default prior's ``.npz`` digest is locked (``assets/policies/shape_prior.fingerprint.json``),
so the bytes written depend on the arrays alone.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from agents.env.actions import View
from agents.planning.shape_prior.config import FORMAT, READABLE_FORMATS, PriorConfig
from agents.planning.shape_prior.fields import DistanceFields
from agents.planning.shape_prior.sight import PriorMeshes
from agents.policies.errors import PolicyError
from motorgen.export import atomic_write

__all__ = ["PriorContents", "load_prior", "save_prior"]


class PriorContents(NamedTuple):
    """What a prior's two files hold: the arguments of ``ShapePrior`` (see there)."""

    config: PriorConfig
    points: np.ndarray
    masks: np.ndarray
    fields: DistanceFields
    sets: Sequence[tuple[str, str, float]]
    views: Sequence[View]
    seat: np.ndarray
    camera: str
    meshes: PriorMeshes | None = None


_MESH_ARRAYS = {"mesh_vertices": "vertices", "mesh_faces": "faces", "mesh_sizes": "sizes",
                "normals": "normals"}  # fmt: skip


def save_prior(prior: PriorContents, path: Path, extra: dict[str, Any]) -> None:
    """``<name>.npz`` (arrays) and ``<name>.json`` (config, sets, views, ``extra``), both
    written atomically."""
    arrays = {"points": prior.points, "masks": prior.masks, "field": prior.fields.values,
              "field_origin": prior.fields.origin, "field_shape": prior.fields.shape}  # fmt: skip
    if prior.meshes is not None:
        arrays.update({name: getattr(prior.meshes, f) for name, f in _MESH_ARRAYS.items()})
    atomic_write(path, _npz_bytes(arrays))
    record = {
        "format": FORMAT if prior.meshes is not None else 2,
        "config": asdict(prior.config),
        "sets": prior.sets,
        "views": [list(v) for v in prior.views],
        "seat": prior.seat.tolist(),
        "camera": prior.camera,
        **extra,
    }
    atomic_write(path.with_suffix(".json"), json.dumps(record, indent=1).encode())


def load_prior(path: str | Path) -> PriorContents:
    """Read ``<name>.npz`` and its ``<name>.json``.

    Raises:
        PolicyError: either file is missing, unreadable, of another format or inconsistent
            with the other.
    """
    path = Path(path)
    try:
        record = json.loads(path.with_suffix(".json").read_text())
        found = record.get("format")
        if found not in READABLE_FORMATS:
            readable = list(READABLE_FORMATS)
            raise PolicyError(f"{path}: shape prior format {found!r}, this motorvpp reads "
                              f"{readable}: rebuild it (vpp-build-prior)")  # fmt: skip
        with np.load(path, allow_pickle=False) as arrays:
            points, masks = arrays["points"], arrays["masks"]
            fields = DistanceFields(arrays["field"], arrays["field_origin"],
                                    arrays["field_shape"])  # fmt: skip
            meshes = None
            if found >= 3:
                meshes = PriorMeshes(**{f: arrays[name] for name, f in _MESH_ARRAYS.items()})
        config = PriorConfig.from_dict(record["config"])
        views = [View(*v) for v in record["views"]]
        sets = record["sets"]
    except PolicyError:
        raise
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise PolicyError(f"{path}: not a shape prior (.npz beside its .json): {exc}") from exc
    n_groups = len(sets) // len(config.sub_yaws_deg)
    expected = (len(sets), len(views), config.n_samples // 8)
    if (
        points.shape != (n_groups, config.n_samples, 3)
        or masks.shape != expected
        or fields.shape.shape != (n_groups, 3)
        or fields.origin.shape != (n_groups, 3)
        or fields.values.shape != (int(fields.shape.astype(np.int64).prod(1).sum()),)
    ):
        raise PolicyError(f"{path}: arrays {points.shape} / {masks.shape} / fields "
                          f"{fields.shape.shape} do not fit its json")  # fmt: skip
    if meshes is not None and not meshes.consistent(n_groups, config.n_samples):
        raise PolicyError(f"{path}: its meshes ({meshes.sizes.shape[0]} groups, normals "
                          f"{meshes.normals.shape}) do not fit its {n_groups} groups")  # fmt: skip
    return PriorContents(config, points, masks, fields, sets, views, np.array(record["seat"]),
                         record["camera"], meshes)  # fmt: skip


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """A compressed ``.npz`` whose bytes depend on the arrays alone: ``np.savez_compressed``
    stamps each member with the current time, so two builds of the same prior would differ and
    no lock could name the default prior's digest."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            member = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            member.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(member, "w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asarray(array), allow_pickle=False)
    return buffer.getvalue()
