"""The part data set an environment draws from: a motorgen directory, or any folder of meshes.

Two kinds of folder:

- a ``motorgen`` output directory (``manifest.jsonl`` + millimetre STLs): the split is a function
  of each motor's generator seed, not of the directory order, so a motor stays in the same split
  however many motors are generated or in which order they are listed;
- a folder of a user's own parts (``*.stl``, ``*.ply``, ``*.obj``, no manifest): each part's id is
  its file name without the suffix, its seed a CRC-32 of that id (so the split is as fixed as a
  motorgen one), its units given by ``units=`` (millimetres by default, like CAD exports). The part
  is placed on the clamp as the env expects a motor: its bounding box centred on the table axis, its
  lowest point on the plate (z = 0). The clamp's jaws close on its width (``Cell.set_body``).

Derived data (coverage ceilings) go to the user's cache folder, never into the data set, which
may be read-only.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np
import trimesh

from agents.common.assets import cache_dir
from agents.common.part_files import MESH_SUFFIXES, PART_SIZE_M

__all__ = [
    "MM_TO_M",
    "UNITS_TO_M",
    "MotorEntry",
    "MotorSet",
    "MotorSetError",
    "manifest_tags",
    "part_seed",
    "split_of",
]

MM_TO_M = 1e-3  # motorgen writes millimetres; the cell and the scanner work in metres
UNITS_TO_M = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}
HELDOUT_EVERY = 5  # one motor in five (by seed) is held out from training

Split = Literal["train", "heldout", "all"]


class MotorSetError(ValueError):
    """The motor directory is missing, empty, or has no motor in the requested split."""


def split_of(seed: int) -> Literal["train", "heldout"]:
    """The fixed split a motor belongs to, from its generator seed."""
    return "heldout" if seed % HELDOUT_EVERY == 0 else "train"


def part_seed(part_id: str) -> int:
    """The seed of a part of a plain mesh folder: a CRC-32 of its id (stable across machines)."""
    return zlib.crc32(part_id.encode())


@dataclass(frozen=True)
class MotorEntry:
    """One part of the data set.

    Attributes:
        motor_id: e.g. "motor_0007", or a mesh file's name without its suffix.
        seed: the generator seed it was built from (a part's: ``part_seed(motor_id)``).
        path: its mesh file.
    """

    motor_id: str
    seed: int
    path: Path

    @property
    def split(self) -> str:
        return split_of(self.seed)


@lru_cache(maxsize=256)
def _load_mesh_m(path: str, mtime_ns: int, scale: float, place: bool) -> trimesh.Trimesh:
    try:
        mesh = trimesh.load_mesh(path, file_type=Path(path).suffix[1:].lower(), force="mesh")
    except (ValueError, OSError, KeyError, IndexError) as exc:
        raise MotorSetError(f"{path}: not a readable mesh ({exc})") from exc
    if mesh.is_empty:
        raise MotorSetError(f"{path}: the mesh has no triangles")
    mesh.apply_scale(scale)
    if place:
        lo, hi = mesh.bounds
        mesh.apply_translation((-0.5 * (lo[0] + hi[0]), -0.5 * (lo[1] + hi[1]), -lo[2]))
    return mesh


@dataclass(frozen=True)
class MotorSet:
    """The parts of one directory: a ``motorgen`` output, or a folder of STL/PLY/OBJ meshes.

    Args:
        directory: the motorgen output directory, or a folder of meshes.
        split: which parts to draw from.
        units: the length unit of a mesh folder's files ("mm" | "cm" | "m" | "in"); a motorgen
            directory is always in millimetres.
    """

    directory: Path
    split: Split = "train"
    units: str = "mm"

    def __post_init__(self) -> None:
        object.__setattr__(self, "directory", Path(self.directory))
        if self.split not in ("train", "heldout", "all"):
            raise MotorSetError(f"split {self.split!r} must be 'train', 'heldout' or 'all'")
        if self.units not in UNITS_TO_M:
            raise MotorSetError(f"units {self.units!r} must be one of {sorted(UNITS_TO_M)}")
        if not self.entries:
            raise MotorSetError(
                f"no parts of split {self.split!r} in {self.directory} (a motorgen directory, "
                f"e.g. `motorgen --n 100 {self.directory}`, or a folder of "
                f"{'/'.join(s[1:].upper() for s in MESH_SUFFIXES)} files; 1 in {HELDOUT_EVERY} "
                "seeds is held out)"
            )

    @property
    def is_motorgen(self) -> bool:
        """A motorgen directory (a manifest), not a plain folder of meshes."""
        return (self.directory / "manifest.jsonl").is_file()

    @property
    def entries(self) -> tuple[MotorEntry, ...]:
        if not self.directory.is_dir():
            raise MotorSetError(f"{self.directory} is not a directory")
        if self.is_motorgen:
            return _read_manifest(self.directory, self.split)
        return _read_mesh_folder(self.directory, self.split)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def ceiling_dir(self) -> Path:
        """Where the coverable ceilings are cached (see agents.env.ceiling): the user's cache
        folder, keyed there by content, so a read-only data set works."""
        return cache_dir("ceiling")

    def mesh(self, index: int) -> trimesh.Trimesh:
        """The part's mesh in metres, in the object frame (cached per process; do not mutate).

        Raises:
            MotorSetError: the file is not a mesh, or its size in metres is not that of a part on
                the turntable (wrong ``units``).
        """
        entry = self.entries[index]
        scale = MM_TO_M if self.is_motorgen else UNITS_TO_M[self.units]
        mesh = _load_mesh_m(str(entry.path), entry.path.stat().st_mtime_ns, scale,
                            not self.is_motorgen)  # fmt: skip
        size = float(np.max(mesh.extents))
        if not PART_SIZE_M[0] <= size <= PART_SIZE_M[1]:
            raise MotorSetError(
                f"{entry.path}: {size:.4g} m across in units {self.units!r}; a part on the "
                f"turntable is {PART_SIZE_M[0]:g} .. {PART_SIZE_M[1]:g} m (wrong units?)"
            )
        return mesh


def manifest_tags(directory: Path) -> dict[str, list[str]]:
    """motor id -> its ``condition`` tags, from a motorgen directory's manifest (what a
    condition report is scored against)."""
    tags = {}
    for line in (Path(directory) / "manifest.jsonl").read_text().splitlines():
        if line.strip():
            record = json.loads(line)
            tags[record["id"]] = list(record.get("condition", []))
    return tags


@lru_cache(maxsize=32)
def _read_manifest(directory: Path, split: str) -> tuple[MotorEntry, ...]:
    manifest = directory / "manifest.jsonl"
    entries = []
    for line_no, line in enumerate(manifest.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            entry = MotorEntry(record["id"], int(record["seed"]), directory / f"{record['id']}.stl")
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise MotorSetError(
                f"{manifest}:{line_no}: not a motorgen manifest line ({exc})"
            ) from exc
        if entry.path.is_file() and split in ("all", entry.split):
            entries.append(entry)
    return tuple(sorted(entries, key=lambda e: e.motor_id))


@lru_cache(maxsize=32)
def _read_mesh_folder(directory: Path, split: str) -> tuple[MotorEntry, ...]:
    paths = sorted(
        p for p in directory.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES
    )
    by_id: dict[str, Path] = {}
    for path in paths:
        if path.stem in by_id:
            raise MotorSetError(f"{directory}: two parts named {path.stem!r} ({by_id[path.stem]}, "
                                f"{path}): part ids are file names without the suffix")  # fmt: skip
        by_id[path.stem] = path
    entries = (MotorEntry(pid, part_seed(pid), path) for pid, path in by_id.items())
    return tuple(e for e in entries if split in ("all", e.split))
