"""The motor data set an environment draws from: a directory of motorgen STLs with a fixed split.

The split is a function of each motor's generator seed, not of the directory order, so a motor
stays in the same split however many motors are generated or in which order they are listed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal

import trimesh

__all__ = ["MM_TO_M", "MotorEntry", "MotorSet", "MotorSetError", "split_of"]

MM_TO_M = 1e-3  # motorgen writes millimetres; the cell and the scanner work in metres
HELDOUT_EVERY = 5  # one motor in five (by seed) is held out from training

Split = Literal["train", "heldout", "all"]


class MotorSetError(ValueError):
    """The motor directory is missing, empty, or has no motor in the requested split."""


def split_of(seed: int) -> Literal["train", "heldout"]:
    """The fixed split a motor belongs to, from its generator seed."""
    return "heldout" if seed % HELDOUT_EVERY == 0 else "train"


@dataclass(frozen=True)
class MotorEntry:
    """One motor of the data set.

    Attributes:
        motor_id: e.g. "motor_0007".
        seed: the generator seed it was built from.
        path: its STL (millimetres).
    """

    motor_id: str
    seed: int
    path: Path

    @property
    def split(self) -> str:
        return split_of(self.seed)


@lru_cache(maxsize=256)
def _load_mesh_m(path: str, mtime_ns: int) -> trimesh.Trimesh:
    mesh = trimesh.load_mesh(path, file_type="stl", process=True)
    mesh.apply_scale(MM_TO_M)
    return mesh


@dataclass(frozen=True)
class MotorSet:
    """The motors of one directory written by ``motorgen`` (``manifest.jsonl`` + STLs).

    Args:
        directory: the motorgen output directory.
        split: which motors to draw from.
    """

    directory: Path
    split: Split = "train"

    def __post_init__(self) -> None:
        object.__setattr__(self, "directory", Path(self.directory))
        if self.split not in ("train", "heldout", "all"):
            raise MotorSetError(f"split {self.split!r} must be 'train', 'heldout' or 'all'")
        if not self.entries:
            raise MotorSetError(
                f"no motors of split {self.split!r} in {self.directory} "
                f"(run `motorgen --n 100 {self.directory}`; 1 in {HELDOUT_EVERY} seeds is held out)"
            )

    @property
    def entries(self) -> tuple[MotorEntry, ...]:
        return _read_manifest(self.directory, self.split)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def ceiling_dir(self) -> Path:
        """Where the coverable ceilings of these motors are cached (see agents.env.ceiling)."""
        return self.directory / ".ceiling"

    def mesh(self, index: int) -> trimesh.Trimesh:
        """The motor's mesh in metres, in the object frame (cached per process; do not mutate)."""
        entry = self.entries[index]
        return _load_mesh_m(str(entry.path), entry.path.stat().st_mtime_ns)


@lru_cache(maxsize=32)
def _read_manifest(directory: Path, split: str) -> tuple[MotorEntry, ...]:
    manifest = directory / "manifest.jsonl"
    if not manifest.is_file():
        raise MotorSetError(f"{manifest} not found: is {directory} a motorgen output directory?")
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
