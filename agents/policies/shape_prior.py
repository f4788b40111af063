"""A next-view planner with a shape prior: the training parts, in every clamping, as hypotheses.

Why: the shipped RL policies replay one routine in the table's frame, and the learned scorer
(``agents.policies.scorer``) has to learn the scanner's geometry from a few thousand labels. What
the simulator knows exactly is what each candidate view shows of a *known* part. So the prior
knows many: the training split of the product family, each lying on its side and standing, at
every yaw. A scan's cloud says which of them the part in the clamp resembles and how it lies (the
clipped mean distance of its points to each hypothesis' surface samples); the next view is the one
with the largest expected new surface over the likely hypotheses, counting a hypothesis' samples
as seen when the cloud explains them (a point within ``near_m``) or when a view already taken
sees them. With no cloud yet, the first view is the one that shows most of every hypothesis at
once. This is hypothesis-based next-best-view planning with a shape database (the idea of
"view planning with object models from a database", discretised on set cover's candidates); the
part in front of the cell is never given, only its family's training parts.

Yaw for free: only the sub-step yaws (0, 10 and 20 deg) of each part and pose are rendered. A
part turned by a further k table steps (30 deg each) shows candidate (pose, t) what the unturned
part shows candidate (pose, t + k): the candidates' table angles are set cover's 12 steps, so a
hypothesis' coverage masks are the rendered ones rolled by k (``tests/policies`` checks it
against a rendering). 72 clampings per part cost 6 renderings.

Files: ``<name>.npz`` (arrays only, read with ``allow_pickle=False``: no code runs on load) and
``<name>.json`` (the configuration, the parts and how it was built). The arrays depend on the
scanner and the seat of the part on the turntable (where views look from, relative to the part),
not on the robot: ``ShapePrior.check`` refuses a cell or camera they were not built for.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from scipy.spatial import cKDTree
from tqdm import tqdm

from agents.baselines.setcover import SetCoverGrid
from agents.env.actions import T_object_camera, View, ViewRanges
from agents.env.observation import p_object_centre
from agents.env.placement import POSES, Placement
from agents.frames import rot_z
from agents.policies.load import PolicyError
from agents.scanner import CameraModel
from agents.scanner.coverage import Coverage
from agents.scanner.raycast import RayScene
from motorgen.export import atomic_write

if TYPE_CHECKING:
    import trimesh

    from agents.cell import Cell
    from agents.env import InspectEnv

__all__ = ["Hypothesis", "PriorConfig", "ShapePrior", "ShapePriorPlanner"]

# popcount of every byte: gains are counted on bit-packed masks (a tenth of the memory)
_POPCOUNT = np.unpackbits(np.arange(256, dtype=np.uint8)[:, None], axis=1).sum(1).astype(np.int32)


@dataclass(frozen=True)
class PriorConfig:
    """How a shape prior is built and read.

    Attributes:
        n_samples: surface samples per part and clamping (a multiple of 8: masks are bit-packed).
        sub_yaws_deg: the yaws rendered per part and pose, within one table step.
        poses: the clampings' poses (``agents.env.placement.POSES``).
        near_m: a hypothesis' sample within this of an observed point counts as seen [m]
            (the cloud is voxelised at 4 mm).
        fit_clip_m: a point's distance to a hypothesis counts at most this in its fit [m] (a
            damaged or foreign feature must not veto an otherwise good match).
        fit_points: cloud points the fit uses (a seeded subset).
        screen_points, screen_keep: every hypothesis is screened with the first
            ``screen_points`` of them, the best ``screen_keep`` are fitted with all.
        top_k: hypotheses the expected gain averages over.
        tau_m: softness of their weights, exp(-(fit - best fit) / tau_m).
        grid: the candidate views (set cover's grid).
    """

    n_samples: int = 2048
    sub_yaws_deg: tuple[float, ...] = (0.0, 10.0, 20.0)
    poses: tuple[str, ...] = POSES
    near_m: float = 0.006
    fit_clip_m: float = 0.02
    fit_points: int = 400
    screen_points: int = 64
    screen_keep: int = 40
    top_k: int = 10
    tau_m: float = 0.003
    grid: SetCoverGrid = field(default_factory=SetCoverGrid)

    def __post_init__(self) -> None:
        if self.n_samples < 8 or self.n_samples % 8:
            raise ValueError(f"n_samples = {self.n_samples} must be a positive multiple of 8")
        step = 360.0 / self.grid.n_turntable
        if not self.sub_yaws_deg or any(not 0.0 <= y < step for y in self.sub_yaws_deg):
            raise ValueError(f"sub_yaws_deg {self.sub_yaws_deg} must lie in [0, {step:g})")
        if not self.poses or any(p not in POSES for p in self.poses):
            raise ValueError(f"poses {self.poses} must be from {POSES}")

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> PriorConfig:
        raw = dict(raw)
        raw["grid"] = SetCoverGrid(**raw.get("grid", {}))
        for name in ("sub_yaws_deg", "poses"):
            if name in raw:
                raw[name] = tuple(raw[name])
        return cls(**raw)


class Hypothesis(NamedTuple):
    """One clamping of one library part: rendered set ``index`` turned by ``steps`` table
    steps (yaw = its sub-yaw + steps x 30 deg), its fit [m] and its weight."""

    index: int
    steps: int
    fit_m: float
    weight: float


def _rz(deg: float) -> np.ndarray:
    return rot_z(deg)[:3, :3]


class ShapePrior:
    """The rendered library: per (part, pose, sub-yaw) set, its samples and what each candidate
    view sees of them.

    Args:
        config: how it was built.
        points: (H, S, 3) float32 samples of each set, in the object frame as clamped [m].
        masks: (H, V, S / 8) uint8, bit-packed: which samples candidate v sees.
        sets: per set, its part id, pose and sub-yaw.
        views: the V candidate views (absolute table angles).
        seat: the 4x4 T_turntable_object0 it was rendered for.
        camera: the scanner model's name.
    """

    def __init__(
        self,
        config: PriorConfig,
        points: np.ndarray,
        masks: np.ndarray,
        sets: Sequence[tuple[str, str, float]],
        views: Sequence[View],
        seat: np.ndarray,
        camera: str,
    ) -> None:
        self.config = config
        self.points = np.asarray(points, dtype=np.float32)
        self.masks = np.asarray(masks, dtype=np.uint8)
        self.sets = [tuple(s) for s in sets]
        self.views = list(views)
        self.seat = np.asarray(seat, dtype=np.float64)
        self.camera = camera
        self.n_turns = config.grid.n_turntable
        self.step_deg = 360.0 / self.n_turns
        self._trees = [cKDTree(p) for p in self.points]
        self._camera_offsets: tuple[bytes | None, np.ndarray] = (None, np.empty((0, 3)))
        self._rotations = [_rz(-self.step_deg * k).T for k in range(self.n_turns)]
        # with no cloud, every rendering is as likely (all turns alike: the table turns them)
        self._everyone = [Hypothesis(h, 0, 0.0, 1.0) for h in range(len(self.sets))]
        self._uniform = self._expected(self._everyone, None, ())

    # --- building ----------------------------------------------------------------------------

    @classmethod
    def build(
        cls,
        parts: Sequence[tuple[str, trimesh.Trimesh]],
        cell: Cell,
        camera: CameraModel,
        ranges: ViewRanges,
        config: PriorConfig | None = None,
    ) -> ShapePrior:
        """Render every part in every pose and sub-yaw from every candidate view.

        Args:
            parts: (part id, mesh in the object frame [m]) of the library (training parts).
            cell: the station (the seat of the part; its robot is not used).
            camera: the scanner model.
            ranges: the action ranges (the candidates' distances).
            config: the build and read settings.
        """
        config = config or PriorConfig()
        views = config.grid.views_in(ranges)
        points, masks, sets = [], [], []
        todo = list(itertools.product(parts, config.poses, config.sub_yaws_deg))
        for (part_id, mesh), pose, yaw in tqdm(todo, desc="shape prior", unit="clamping"):
            placement = Placement(yaw_deg=yaw, pose=pose)
            placed = mesh if placement.is_nominal else placement.apply(mesh)
            coverage = Coverage(placed, n_samples=config.n_samples, seed=0, camera=camera,
                                scene=RayScene(placed))  # fmt: skip
            centre = p_object_centre(placed.vertices)  # where the cell would look for this part
            seen = [coverage.visible_mask(T_object_camera(cell, v, centre)) for v in views]
            points.append(coverage.points.astype(np.float32))
            masks.append(np.packbits(np.asarray(seen, dtype=bool), axis=1))
            sets.append((part_id, pose, float(yaw)))
        seat = cell.config.layout.T_turntable_object0
        return cls(config, np.stack(points), np.stack(masks), sets, views, np.asarray(seat),
                   camera.name)  # fmt: skip

    def save(self, path: Path, extra: dict[str, Any]) -> None:
        """``<name>.npz`` (arrays) and ``<name>.json`` (config, sets, views, ``extra``), both
        written atomically."""
        import io

        buffer = io.BytesIO()
        np.savez_compressed(buffer, points=self.points, masks=self.masks)
        atomic_write(path, buffer.getvalue())
        record = {
            "config": asdict(self.config),
            "sets": self.sets,
            "views": [list(v) for v in self.views],
            "seat": self.seat.tolist(),
            "camera": self.camera,
            **extra,
        }
        atomic_write(path.with_suffix(".json"), json.dumps(record, indent=1).encode())

    @classmethod
    def load(cls, path: str | Path) -> ShapePrior:
        """Read ``<name>.npz`` and its ``<name>.json``.

        Raises:
            PolicyError: either file is missing, unreadable or inconsistent with the other.
        """
        path = Path(path)
        try:
            record = json.loads(path.with_suffix(".json").read_text())
            with np.load(path, allow_pickle=False) as arrays:
                points, masks = arrays["points"], arrays["masks"]
            config = PriorConfig.from_dict(record["config"])
            views = [View(*v) for v in record["views"]]
            prior = cls(config, points, masks, record["sets"], views, np.array(record["seat"]),
                        record["camera"])  # fmt: skip
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise PolicyError(f"{path}: not a shape prior (.npz beside its .json): {exc}") from exc
        n_sets, n_views = len(prior.sets), len(views)
        expected = (n_sets, n_views, config.n_samples // 8)
        if points.shape != (n_sets, config.n_samples, 3) or masks.shape != expected:
            raise PolicyError(f"{path}: arrays {points.shape} / {masks.shape} do not fit its json")
        return prior

    def check(self, cell: Cell, camera: CameraModel) -> None:
        """Refuse a cell whose seat, or a scanner, the prior was not rendered for.

        Raises:
            PolicyError: the seat or the camera differs.
        """
        seat = np.asarray(cell.config.layout.T_turntable_object0, dtype=np.float64)
        if not np.allclose(seat, self.seat, atol=1e-6) or camera.name != self.camera:
            raise PolicyError(
                f"shape prior rendered for camera {self.camera!r} and seat {self.seat.tolist()}; "
                f"this cell has {camera.name!r} and {seat.tolist()}: rebuild it (vpp-build-prior)"
            )

    # --- reading a cloud ---------------------------------------------------------------------

    def hypotheses(self, points_object: np.ndarray) -> list[Hypothesis]:
        """The ``top_k`` clampings of library parts that best explain the cloud, weighted.

        Args:
            points_object: (M, 3) observed points in the object frame [m], M >= 1.
        """
        cfg = self.config
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        rng = np.random.default_rng(0)
        fit = cloud[rng.permutation(len(cloud))[: cfg.fit_points]]
        # the cloud turned back by k table steps, into each rendered set's frame: (K, n, 3)
        turned = np.stack([fit @ r for r in self._rotations])

        def fits(h: int, steps: np.ndarray, n: int) -> np.ndarray:
            """Fit of set h turned by each of ``steps``, on the first n points (one query)."""
            d, _ = self._trees[h].query(turned[steps, :n].reshape(-1, 3),
                                        distance_upper_bound=cfg.fit_clip_m)  # fmt: skip
            return np.minimum(d, cfg.fit_clip_m).reshape(len(steps), -1).mean(axis=1)

        every = np.arange(self.n_turns)
        screen = np.stack([fits(h, every, cfg.screen_points) for h in range(len(self.sets))])
        keep = np.argsort(screen, axis=None, kind="stable")[: cfg.screen_keep]
        fitted = sorted(
            (float(fits(h, np.array([k]), cfg.fit_points)[0]), int(h), int(k))
            for h, k in zip(*np.unravel_index(keep, screen.shape), strict=True)
        )
        best = fitted[0][0]
        return [Hypothesis(h, k, s, math.exp(-(s - best) / cfg.tau_m))
                for s, h, k in fitted[: cfg.top_k]]  # fmt: skip

    def expected_gain(self, points_object: np.ndarray, taken: Sequence[int]) -> np.ndarray:
        """Expected new samples per candidate view (weighted over the likely hypotheses).

        The views taken are needed, not only the cloud: a sample the best hypotheses have and
        the part lacks is never explained by the cloud, and would draw the same view again and
        again (inferring the views from the cloud failed the same way, docs/results.md).

        Args:
            points_object: (M, 3) observed points in the object frame [m] (M may be 0).
            taken: indices (into ``views``) of the views scanned so far.

        Returns:
            (V,) expected gains, in samples.
        """
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        if not len(cloud):  # nothing seen yet (or scans that saw nothing: not their views again)
            return self._expected(self._everyone, None, taken) if taken else self._uniform.copy()
        return self._expected(self.hypotheses(cloud), cloud, taken)

    def _expected(
        self, hypotheses: Sequence[Hypothesis], cloud: np.ndarray | None, taken: Sequence[int]
    ) -> np.ndarray:
        cfg = self.config
        tree = None if cloud is None else cKDTree(cloud)
        gain = np.zeros(len(self.views))
        for hyp in hypotheses:
            # the set's samples and masks as this hypothesis lies: k steps further turned
            masks = self._turned_masks(hyp)
            seen = np.zeros(cfg.n_samples, dtype=bool)
            if tree is not None:
                placed = self.points[hyp.index] @ self._rotations[-hyp.steps % self.n_turns]
                seen = tree.query(placed, distance_upper_bound=cfg.near_m)[0] <= cfg.near_m
            packed_seen = np.packbits(seen)
            for v in taken:
                packed_seen |= masks[v]
            counts = _POPCOUNT[masks & ~packed_seen].sum(1)
            gain += hyp.weight * counts
        return gain

    def _turned_masks(self, hyp: Hypothesis) -> np.ndarray:
        """(V, S / 8) masks of set ``hyp.index`` turned by ``hyp.steps`` table steps: candidate
        (pose, t) of the turned part sees what (pose, t + steps) saw of the rendered one."""
        shaped = self.masks[hyp.index].reshape(-1, self.n_turns, self.masks.shape[-1])
        return np.roll(shaped, -hyp.steps, axis=1).reshape(self.masks.shape[1:])

    def nearest_views(
        self, cell: Cell, centre: np.ndarray, T_object_scans: Sequence[np.ndarray],
        tolerance_m: float = 0.08,
    ) -> list[int]:  # fmt: skip
        """The candidates the scans were taken from, to count as seen (``expected_gain``'s
        ``taken``): each scan's camera, in the object frame at the table angle it was taken at,
        matched to the candidate whose camera (looking at ``centre``) is nearest. A scan farther
        than ``tolerance_m`` from every candidate matches none: it was taken off the grid, and
        nothing is assumed seen by it.
        """
        if not len(T_object_scans):
            return []
        # a candidate's camera sits at a fixed offset from the look-at centre (on the table's
        # axis): the offsets are computed once per station
        key = (np.asarray(cell.T_base_turntable).tobytes(), self.seat.tobytes())
        if self._camera_offsets[0] != key:
            zero = np.zeros(3)
            offsets = np.array([T_object_camera(cell, v, zero)[:3, 3] for v in self.views])
            self._camera_offsets = (key, offsets)
        cameras = self._camera_offsets[1] + np.asarray(centre, dtype=np.float64)
        taken = []
        for T in T_object_scans:
            distance = np.linalg.norm(cameras - np.asarray(T)[:3, 3], axis=1)
            if distance.min() <= tolerance_m:
                taken.append(int(np.argmin(distance)))
        return taken

    def ranking(self, points_object: np.ndarray, taken: Sequence[int]) -> np.ndarray:
        """Candidate indices, best expected gain first (ties: the grid's order)."""
        return np.argsort(-self.expected_gain(points_object, taken), kind="stable")


class ShapePriorPlanner:
    """The prior's best candidate the cell can reach (``Planner`` protocol); it remembers the
    views it took, as a service session does.

    Args:
        prior: the rendered library.
        name: the name in result tables.
    """

    def __init__(self, prior: ShapePrior, name: str = "shape_prior") -> None:
        self.prior, self.name = prior, name
        self._env: InspectEnv | None = None
        self._taken: list[int] = []

    @classmethod
    def load(cls, path: str | Path) -> ShapePriorPlanner:
        return cls(ShapePrior.load(path), Path(path).stem)

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        self.prior.check(env.cell, env.camera)
        self._env = env
        self._taken = []

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray | None:
        env = self._env
        if env is None:
            raise RuntimeError("call begin_episode() before act()")
        for k in self.prior.ranking(env.cloud(), self._taken):
            view = self.prior.views[k]
            if env.can_take(view):
                self._taken.append(int(k))
                return env.action_for(view)
        return None
