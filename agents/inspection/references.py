"""Intact reference parts of the product family, labelled per component: what a condition report
compares the scanned cloud with.

A returned core comes without its CAD, but its family is parametric: ``motorgen`` builds intact
members of it (both layouts) from seeds of its training split. Each reference keeps its mesh
(for what the views taken could see of it) and area-uniform surface samples with their component
labels and normals, in the object frame as motorgen writes it (lying, drive end +x) [m]. The
condition estimator aligns the best of them to the cloud (``agents.inspection.alignment``) and
reads, component by component, what the cloud shows where the reference has surface.

The atlas is built deterministically from its settings (about 10 s for 96 parts on one core) and
kept in the user cache, keyed by those settings; no file of it is shipped.
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import asdict, dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from agents.common.assets import cache_dir
from agents.env.motors import split_of
from motorgen.export import atomic_write
from motorgen.spec import LABELS

__all__ = ["AtlasConfig", "Reference", "ReferenceAtlas"]


@dataclass(frozen=True)
class AtlasConfig:
    """Which references the atlas holds.

    Attributes:
        run_seed: motorgen run seed the references are drawn from (a run no evaluation plays).
        per_family: intact references per layout family.
        families: the layouts (``motorgen.families.FAMILIES``).
        n_samples: surface samples per reference (2 mm apart on a starter-sized part at 16384).
    """

    run_seed: int = 4242
    per_family: int = 48
    families: tuple[str, ...] = ("classic", "offset")
    n_samples: int = 16384

    @property
    def key(self) -> str:
        """A short digest of the settings: the cache file's name."""
        raw = json.dumps(asdict(self), sort_keys=True).encode()
        return hashlib.blake2b(raw, digest_size=6).hexdigest()


@dataclass(frozen=True)
class Reference:
    """One intact reference part in motorgen's object frame [m].

    Attributes:
        name: ``<family>/<seed>``.
        vertices, faces: its mesh.
        points, normals: its surface samples and their outward normals.
        labels: (n,) component index of each sample into ``motorgen.spec.LABELS``.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    labels: np.ndarray

    @property
    def family(self) -> str:
        """Its layout family (``classic``, ``offset``)."""
        return self.name.split("/")[0]

    @cached_property
    def tree(self) -> cKDTree:
        """A k-d tree of its samples (the alignment's correspondences)."""
        return cKDTree(self.points)

    @cached_property
    def other_distance(self) -> np.ndarray:
        """(n,) each sample's distance to the nearest sample of another component [m]: a
        component's distal surface (its bolt heads' tops, its studs' ends) is what only it can
        explain; surface next to a neighbour is explained by the neighbour whether it is there
        or not."""
        out = np.full(len(self.points), np.inf)
        for label in np.unique(self.labels):
            mine = self.labels == label
            if mine.all():
                continue
            out[mine] = cKDTree(self.points[~mine]).query(self.points[mine])[0]
        return out

    def round_range(self, name: str) -> tuple[float, float]:
        """The x range [m] of component ``name``'s main cylinder (its samples within 0.5 mm of a
        cylinder fitted to them: the yoke without its seam bands, the solenoid's can without
        its crimp and cap), where a dent or a gouge is looked for."""
        from agents.inspection.surface import fit_cylinder

        cache = self.__dict__.setdefault("_round", {})
        if name not in cache:
            pts = self.points[self.component(name)]
            if len(pts) < 30:
                cache[name] = (0.0, 0.0)
            else:
                _, r = fit_cylinder(pts)
                on = pts[np.abs(r) < 5e-4, 0]
                cache[name] = (float(on.min()), float(on.max())) if len(on) else (0.0, 0.0)
        return cache[name]

    @cached_property
    def axis_centre(self) -> np.ndarray:
        """(0, 0, z) a point of the motor's axis (x) in its frame: y = 0 on the axis (motorgen's
        frame), z at the yoke's middle; what the roll search turns about and the sectors of the
        flange and the nose are counted about."""
        housing = self.points[self.component("housing")]
        z = 0.5 * (housing[:, 2].min() + housing[:, 2].max()) if len(housing) else 0.0
        return np.array([0.0, 0.0, z])

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners of its samples' box."""
        return self.points.min(0), self.points.max(0)

    def component(self, name: str) -> np.ndarray:
        """Indices of the samples of component ``name``."""
        return np.flatnonzero(self.labels == LABELS.index(name))


def _build_reference(family: str, seed: int, n_samples: int) -> Reference:
    from motorgen.assemble import build_motor
    from motorgen.clouds import sample_cloud
    from motorgen.sampling import sample
    from motorgen.variant import Variant

    motor = build_motor(sample(seed), Variant(family))
    cloud = sample_cloud(motor.mesh, motor.labels, n_samples, seed)
    return Reference(
        name=f"{family}/{seed}",
        vertices=np.asarray(motor.mesh.vertices, dtype=np.float64) * 1e-3,
        faces=np.asarray(motor.mesh.faces, dtype=np.int32),
        points=cloud.points.astype(np.float64) * 1e-3,
        normals=cloud.normals.astype(np.float64),
        labels=cloud.labels,
    )


class ReferenceAtlas:
    """The intact references (see the module docstring)."""

    def __init__(self, config: AtlasConfig, references: list[Reference]) -> None:
        self.config, self.references = config, references

    def __len__(self) -> int:
        return len(self.references)

    @classmethod
    def build(cls, config: AtlasConfig | None = None) -> ReferenceAtlas:
        """Build the references from motorgen (training-split seeds of ``config.run_seed``)."""
        from motorgen.sampling import motor_seed

        config = config or AtlasConfig()
        seeds = [s for s in (motor_seed(config.run_seed, i) for i in range(10 * config.per_family))
                 if split_of(s) == "train"][: config.per_family]  # fmt: skip
        refs = [_build_reference(f, s, config.n_samples) for f in config.families for s in seeds]
        return cls(config, refs)

    @staticmethod
    def cache_path(config: AtlasConfig | None = None, directory: Path | None = None) -> Path:
        """Where the atlas of ``config`` is kept (the user cache by default)."""
        config = config or AtlasConfig()
        return (directory or cache_dir("inspection")) / f"atlas-{config.key}.npz"

    @classmethod
    def ensure_cached(cls, config: AtlasConfig | None = None) -> Path:
        """Build the atlas into the cache unless it is there (a service's start, an image)."""
        path = cls.cache_path(config)
        if not path.is_file():
            cls.default(config)
        return path

    @classmethod
    def default(cls, config: AtlasConfig | None = None, directory: Path | None = None):
        """The atlas of ``config``, read from the user cache or built there at first use."""
        config = config or AtlasConfig()
        path = cls.cache_path(config, directory)
        if path.is_file():
            try:
                return cls.load(path, config)
            except (OSError, ValueError, KeyError):
                pass  # a damaged cache file is rebuilt
        atlas = cls.build(config)
        atlas.save(path)
        return atlas

    def save(self, path: Path) -> None:
        """One ``.npz`` (arrays only), written atomically."""
        arrays: dict[str, np.ndarray] = {"config": np.array(json.dumps(asdict(self.config)))}
        for i, r in enumerate(self.references):
            arrays.update({f"{i}/name": np.array(r.name), f"{i}/vertices": r.vertices,
                           f"{i}/faces": r.faces, f"{i}/points": r.points.astype(np.float32),
                           f"{i}/normals": r.normals.astype(np.float32),
                           f"{i}/labels": r.labels})  # fmt: skip
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        atomic_write(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path: Path, config: AtlasConfig) -> ReferenceAtlas:
        """Read an atlas written by ``save``.

        Raises:
            ValueError: the file holds another atlas than ``config``.
        """
        with np.load(path, allow_pickle=False) as a:
            if json.loads(str(a["config"])) != json.loads(json.dumps(asdict(config))):
                raise ValueError(f"{path}: an atlas of other settings")
            n = len(config.families) * config.per_family
            refs = [Reference(str(a[f"{i}/name"]), a[f"{i}/vertices"], a[f"{i}/faces"],
                              a[f"{i}/points"].astype(np.float64),
                              a[f"{i}/normals"].astype(np.float64), a[f"{i}/labels"])
                    for i in range(n)]  # fmt: skip
        return cls(config, refs)
