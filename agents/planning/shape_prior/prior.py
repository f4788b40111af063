"""A shape prior: the training parts, in every clamping, as hypotheses.

Why: the shipped RL policies replay one routine in the table's frame, and a learned scorer has
to learn the scanner's geometry from thousands of labels (tried and removed: docs/results.md). What
the simulator knows exactly is what each candidate view shows of a *known* part. So the prior
knows many: the training split of the product family, each lying on its side and standing, at
every yaw. A scan's cloud says which of them the part in the clamp resembles and how it lies (the
clipped mean distance of its points to each hypothesis' surface samples); the next view is the one
with the largest expected new surface over the likely hypotheses, counting a hypothesis' samples
as seen when the cloud explains them (an observed point within 4-6 mm) or when a view already
taken sees them. With no cloud yet, the first view is the one that shows most of every hypothesis at
once. This is hypothesis-based next-best-view planning with a shape database (the idea of
"view planning with object models from a database", discretised on set cover's candidates); the
part in front of the cell is never given, only its family's training parts.

Yaw for free: only the sub-step yaws (0, 10 and 20 deg) of each part and pose are rendered. A
part turned by a further k table steps (30 deg each) shows candidate (pose, t) what the unturned
part shows candidate (pose, t + k): the candidates' table angles are set cover's 12 steps, so a
hypothesis' coverage masks are the rendered ones rolled by k (``tests/policies`` checks it
against a rendering). 72 clampings per part cost 6 renderings.

Fast enough to serve (~10 ms a decision on one core, against ~0.2 s with k-d trees): each part
and pose carries a distance field (its samples' clipped distance at the corners of a 4 mm
lattice, built once with the prior), so fitting the cloud to 1,440 clampings is array lookups:
a screen on every second corner, then trilinear reads for the best 40. Whether the cloud
explains a sample is one lookup in the cloud's dilated voxel grid.

Files (``files``): ``<name>.npz`` (arrays only, read with ``allow_pickle=False``: no code runs
on load) and ``<name>.json`` (the configuration, the parts and how it was built). The arrays
depend on the scanner and the seat of the part on the turntable (where views look from, relative
to the part), not on the robot: ``ShapePrior.check`` refuses a cell or camera they were not built
for.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import math
import threading
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm import tqdm

from agents.common.frames import rot_z
from agents.env.actions import T_object_camera, View, ViewRanges
from agents.env.observation import p_object_centre
from agents.env.placement import Placement
from agents.planning.shape_prior.config import Hypothesis, PriorConfig
from agents.planning.shape_prior.fields import CoarseScreen, DistanceFields, Occupancy, in_grid
from agents.planning.shape_prior.files import PriorContents, load_prior, save_prior
from agents.planning.shape_prior.sight import PriorMeshes, PriorSight
from agents.policies.errors import PolicyError
from agents.scanner import CameraModel
from agents.scanner.coverage import Coverage
from agents.scanner.raycast import RayScene

if TYPE_CHECKING:
    import trimesh

    from agents.cell import Cell

__all__ = ["ShapePrior"]


def _rz(deg: float) -> np.ndarray:
    return rot_z(deg)[:3, :3]


class ShapePrior:
    """The rendered library: per part and pose, its samples and distance field; per (part,
    pose, sub-yaw) set, what each candidate view sees of them.

    Args:
        config: how it was built.
        points: (G, S, 3) float32 samples of each part-and-pose, in the object frame as clamped
            at yaw 0 [m] (a set at sub-yaw y has them turned by y: sampling is seeded per face).
        masks: (G x n_sub, V, S / 8) uint8, bit-packed: which samples candidate v sees; sets are
            part-and-pose major, sub-yaw minor.
        fields: the distance fields of ``points`` (``DistanceFields``).
        sets: per set, its part id, pose and sub-yaw.
        views: the V candidate views (absolute table angles).
        seat: the 4x4 T_turntable_object0 it was rendered for.
        camera: the scanner model's name.
        meshes: the part-and-pose meshes and the samples' normals (``sight``: what a hypothesis
            shows from a scan off the candidates); None for a prior of format 2, whose
            off-grid scans count only what the cloud explains.
    """

    def __init__(
        self,
        config: PriorConfig,
        points: np.ndarray,
        masks: np.ndarray,
        fields: DistanceFields,
        sets: Sequence[tuple[str, str, float]],
        views: Sequence[View],
        seat: np.ndarray,
        camera: str,
        meshes: PriorMeshes | None = None,
    ) -> None:
        self.config = config
        self.meshes = meshes
        self.points = np.asarray(points, dtype=np.float32)
        self.masks = np.asarray(masks, dtype=np.uint8)
        self.fields = fields
        self.sets = [tuple(s) for s in sets]
        self.views = list(views)
        self.seat = np.asarray(seat, dtype=np.float64)
        self.camera = camera
        self.n_turns = config.grid.n_turntable
        self.step_deg = 360.0 / self.n_turns
        n_sub = len(config.sub_yaws_deg)
        self.n_sub = n_sub
        # hypothesis yaw j of a part-and-pose: sub-yaw j % n_sub turned by j // n_sub steps
        self._yaw_sub = np.tile(np.arange(n_sub), self.n_turns)
        self._yaw_steps = np.repeat(np.arange(self.n_turns), n_sub)
        yaws = np.asarray(config.sub_yaws_deg)[self._yaw_sub] + self.step_deg * self._yaw_steps
        # row-vector form: points @ _turn[j] turn by yaw j, @ _unturn[j] (its inverse) turn back
        self._turn = np.stack([_rz(y).T for y in yaws]).astype(np.float32)
        self._unturn = np.ascontiguousarray(self._turn.transpose(0, 2, 1))
        self._offsets = fields.offsets
        self._origin32 = fields.origin.astype(np.float32)
        # how far a sample of any hypothesis can lie (any yaw), plus the seen margin
        margin = (config.seen_reach + 1) * config.seen_voxel_m
        radius = float(np.hypot(self.points[..., 0], self.points[..., 1]).max(initial=0.0))
        self._bound = (radius + margin, float(self.points[..., 2].min(initial=0.0)) - margin,
                       float(self.points[..., 2].max(initial=0.0)) + margin)  # fmt: skip
        self._screen = CoarseScreen(fields, config.screen_stride)
        self._camera_offsets: tuple[bytes | None, np.ndarray] = (None, np.empty((0, 3)))
        self._last_fit: tuple[bytes, tuple[Hypothesis, ...]] | None = None
        self._last_occupancy: tuple[bytes, dict[int, Occupancy]] | None = None
        self._last_seen: tuple[tuple, np.ndarray] | None = None
        self._placed: dict[tuple[int, int], np.ndarray] = {}
        self._placed_lock = threading.Lock()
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
        points, masks, sets, meshes, normals = [], [], [], [], []
        todo = list(itertools.product(parts, config.poses, config.sub_yaws_deg))
        for (part_id, mesh), pose, yaw in tqdm(todo, desc="shape prior", unit="clamping"):
            placement = Placement(yaw_deg=yaw, pose=pose)
            placed = mesh if placement.is_nominal else placement.apply(mesh)
            coverage = Coverage(placed, n_samples=config.n_samples, seed=0, camera=camera,
                                scene=RayScene(placed))  # fmt: skip
            centre = p_object_centre(placed.vertices)  # where the cell would look for this part
            seen = [coverage.visible_mask(T_object_camera(cell, v, centre)) for v in views]
            if yaw == config.sub_yaws_deg[0]:  # the part-and-pose's samples, back at yaw 0
                points.append((coverage.points @ _rz(yaw)).astype(np.float32))
                normals.append(coverage.normals @ _rz(yaw))
                unturned = placed.copy()
                unturned.vertices = placed.vertices @ _rz(yaw)
                meshes.append(unturned)
            masks.append(np.packbits(np.asarray(seen, dtype=bool), axis=1))
            sets.append((part_id, pose, float(yaw)))
        fields = DistanceFields.of(np.stack(points), config.field_voxel_m, config.fit_clip_m)
        seat = cell.config.layout.T_turntable_object0
        sight = PriorMeshes.of(meshes, np.stack(normals))
        return cls(config, np.stack(points), np.stack(masks), fields, sets, views,
                   np.asarray(seat), camera.name, sight)  # fmt: skip

    def save(self, path: Path, extra: dict[str, Any]) -> None:
        """``<name>.npz`` (arrays) and ``<name>.json`` (config, sets, views, ``extra``), both
        written atomically (``files.save_prior``)."""
        contents = PriorContents(self.config, self.points, self.masks, self.fields, self.sets,
                                 self.views, self.seat, self.camera, self.meshes)  # fmt: skip
        save_prior(contents, path, extra)

    @classmethod
    def load(cls, path: str | Path) -> ShapePrior:
        """Read ``<name>.npz`` and its ``<name>.json`` (``files.load_prior``).

        Raises:
            PolicyError: either file is missing, unreadable, of another format or inconsistent
                with the other.
        """
        return cls(*load_prior(path))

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

        A clamping's fit is the mean clipped distance of the cloud's points to its samples, read
        from the part-and-pose's distance field with the cloud turned back by the clamping's
        yaw: every part, pose and 10-deg yaw is screened on the coarse lattice, the best
        ``screen_keep`` are read again with all fit points, interpolated.

        Args:
            points_object: (M, 3) observed points in the object frame [m], M >= 1.
        """
        # a point metres away fits no hypothesis whether it is there or at 10 m (int32 indices)
        cloud = np.clip(np.asarray(points_object, dtype=np.float32).reshape(-1, 3), -10.0, 10.0)
        # the planner and the coverage estimate read the same cloud in one decision: fit it once
        key = _digest(cloud)
        last = self._last_fit
        if last is not None and last[0] == key:
            return list(last[1])
        found = self._hypotheses(cloud)
        self._last_fit = (key, tuple(found))
        return found

    def _hypotheses(self, cloud: np.ndarray) -> list[Hypothesis]:
        cfg = self.config
        fit = cloud[np.random.default_rng(0).permutation(len(cloud))[: cfg.fit_points]]
        unturned = fit[None] @ self._unturn  # (yaws, n, 3): the cloud in each yaw-0 frame
        screen = self._screen.mean_distances(unturned[:, : cfg.screen_points], cfg.field_voxel_m)
        keep = np.argsort(screen, axis=None, kind="stable")[: cfg.screen_keep]
        group, yaw = np.unravel_index(keep, screen.shape)
        fits = self._interpolated(group, unturned[yaw]).mean(axis=1)
        order = np.argsort(fits, kind="stable")[: cfg.top_k]
        best = fits[order[0]]
        return [Hypothesis(int(group[o] * self.n_sub + self._yaw_sub[yaw[o]]),
                           int(self._yaw_steps[yaw[o]]), float(fits[o]),
                           math.exp(-(fits[o] - best) / cfg.tau_m)) for o in order]  # fmt: skip

    def _interpolated(self, group: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(K, n) clipped distances [m] of (K, n, 3) points to part-and-pose ``group`` (K,),
        trilinear between the corners; a point outside the field is at the clip."""
        f = self.fields
        at = points / np.float32(self.config.field_voxel_m) - self._origin32[group][:, None, :]
        at = np.ascontiguousarray(np.moveaxis(at, -1, 0))  # (3, K, n): each axis contiguous
        corner = np.floor(at).astype(np.int32)
        frac = at - corner  # float64 (float32 minus int32)
        n = f.shape[group].T[:, :, None]  # (3, K, 1)
        inside = in_grid(np.moveaxis(corner, 0, -1), np.moveaxis(n - 1, 0, -1))
        np.maximum(corner, 0, out=corner)  # np.clip with array bounds: 0.13 ms more
        np.minimum(corner, n - 2, out=corner)
        sx, sy = n[1] * n[2], n[2]
        base = self._offsets[group][:, None] + corner[0] * sx + corner[1] * sy
        base += corner[2]
        fx, fy, fz = frac
        gz = 1 - fz
        total = np.zeros(base.shape, dtype=np.float32)
        for dx, wx in ((0, 1 - fx), (1, fx)):
            for dy, wy in ((0, 1 - fy), (1, fy)):
                at_xy = base + (dx * sx + dy * sy)
                total += (wx * wy) * (gz * f.values[at_xy] + fz * f.values[at_xy + 1])
        total[~inside] = 255.0
        return total * np.float32(self.config.fit_clip_m / 255.0)

    def expected_gain(
        self,
        points_object: np.ndarray,
        taken: Sequence[int],
        off_grid: Sequence[np.ndarray] = (),
    ) -> np.ndarray:
        """Expected new samples per candidate view (weighted over the likely hypotheses).

        The views taken are needed, not only the cloud: a sample the best hypotheses have and
        the part lacks is never explained by the cloud, and would draw the same view again and
        again (inferring the views from the cloud failed the same way, docs/results.md).

        Args:
            points_object: (M, 3) observed points in the object frame [m] (M may be 0).
            taken: indices (into ``views``) of the views scanned so far.
            off_grid: 4x4 camera poses (object frame) of scans taken off the candidates: what
                they showed of each hypothesis is ray cast (``sight``; a prior without meshes
                counts only what the cloud explains of them).

        Returns:
            (V,) expected gains, in samples.
        """
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        if not len(cloud):  # nothing seen yet (or scans that saw nothing: not their views again)
            return self._expected(self._everyone, None, taken) if taken else self._uniform.copy()
        return self._expected(self.hypotheses(cloud), cloud, taken, off_grid)

    def _expected(
        self,
        hypotheses: Sequence[Hypothesis],
        cloud: np.ndarray | None,
        taken: Sequence[int],
        off_grid: Sequence[np.ndarray] = (),
    ) -> np.ndarray:
        # every hypothesis at once: its masks and samples as it lies (k steps further turned)
        masks = np.stack([self._turned_masks(hyp) for hyp in hypotheses])  # (K, V, S / 8)
        seen = np.zeros((len(hypotheses), masks.shape[-1]), dtype=np.uint8)
        if cloud is not None:
            seen = self._cloud_seen(hypotheses, cloud, self.config.seen_reach).copy()
        if len(taken):
            seen |= np.bitwise_or.reduce(masks[:, list(taken)], axis=1)
        if len(off_grid) and self.sight is not None:
            seen |= self._cast(hypotheses, off_grid)
        new = masks & ~seen[:, None, :]
        words = new.view(np.uint64) if new.shape[-1] % 8 == 0 else new  # fewer, wider counts
        return np.array([hyp.weight for hyp in hypotheses]) @ np.bitwise_count(words).sum(axis=-1)

    def _cast(self, hypotheses: Sequence[Hypothesis], poses: Sequence[np.ndarray]) -> np.ndarray:
        """(K, S / 8) packed: what scans from ``poses`` showed of each hypothesis (``sight``)."""
        asked = [(hyp.index // self.n_sub, self.yaw_deg(hyp), T)
                 for hyp in hypotheses for T in poses]  # fmt: skip
        cast = np.stack(self.sight.shown_many(asked)).reshape(len(hypotheses), len(poses), -1)
        return np.bitwise_or.reduce(cast, axis=1)

    def seen_fractions(
        self,
        hypotheses: Sequence[Hypothesis],
        points_object: np.ndarray,
        shown: np.ndarray | None,
        reach: int | None = None,
    ) -> np.ndarray:
        """(K,) the share of each hypothesis' viewable samples (those some candidate sees) that
        the cloud explains or a scan shows: each hypothesis' own coverage, the basis of the
        coverage estimate (``agents.inspection``). ``shown``: (K, S / 8) packed, what the scans
        show of each (``scans_shown``), or None; ``reach``: the cloud's seen-voxel reach
        (default: the prior's ``seen_reach``)."""
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        index = np.array([hyp.index for hyp in hypotheses])
        seen = np.zeros((len(hypotheses), self.masks.shape[-1]), dtype=np.uint8)
        if len(cloud):
            reach = self.config.seen_reach if reach is None else reach
            seen = self._cloud_seen(hypotheses, cloud, reach).copy()
        if shown is not None:
            seen |= shown
        viewable = self._viewable[index]
        n_viewable = np.bitwise_count(viewable).sum(axis=-1)
        n_seen = np.bitwise_count(seen & viewable).sum(axis=-1)
        return n_seen / np.maximum(n_viewable, 1)

    def unexplained_share(
        self, hyp: Hypothesis, points_object: np.ndarray, shown: np.ndarray, reach: int
    ) -> float:
        """The share of ``hyp``'s samples that the scans show and no cloud point explains
        within ``reach`` voxels: surface the hypothesis says the scans should have shown and
        they did not. Low for a part of the library's family (its best hypotheses lie a few
        millimetres off), high for a part of another product, whose best explanation still
        puts a motor's surface where the views looked (docs/results.md). NaN without a cloud.

        Args:
            hyp: the hypothesis (the best of ``hypotheses``).
            points_object: (M, 3) the cloud in the object frame [m].
            shown: (S / 8,) packed, what the scans show of ``hyp`` (a row of ``scans_shown``).
            reach: the cloud's seen-voxel reach.
        """
        cloud = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
        if not len(cloud):
            return float("nan")
        explained = np.packbits(self._occupancy(cloud, reach, _digest(cloud)).covers(
            self.placed(hyp)))  # fmt: skip
        n_shown = int(np.bitwise_count(shown).sum())
        return float(np.bitwise_count(shown & ~explained).sum()) / max(n_shown, 1)

    def scans_shown(
        self,
        hypotheses: Sequence[Hypothesis],
        cell: Cell,
        centre: np.ndarray,
        T_object_scans: Sequence[np.ndarray],
        cast: bool = True,
    ) -> tuple[np.ndarray, int] | None:
        """(K, S / 8) packed: the samples of each hypothesis that the scans show, and how many
        scans were ray cast. A scan from a candidate (``nearest_views``) reads its rendered
        masks; one off the grid is ray cast on the hypothesis' mesh from its own pose
        (``sight``). None when a scan is off the grid and the prior has no meshes (format 2)
        or ``cast`` is False: what it showed is not known."""
        taken, off = self.split_scans(cell, centre, T_object_scans)
        if off and (self.sight is None or not cast):
            return None
        shown = self._shown(hypotheses, taken)
        if off:
            shown |= self._cast(hypotheses, off)
        return shown, len(off)

    def without_sight(self) -> ShapePrior:
        """The same prior without its meshes (as a format-2 prior reads): the calibration
        reads off-grid scans this way too, for such priors' ``cloud`` evidence."""
        return ShapePrior(self.config, self.points, self.masks, self.fields, self.sets,
                          self.views, self.seat, self.camera)  # fmt: skip

    def yaw_deg(self, hyp: Hypothesis) -> float:
        """``hyp``'s yaw [deg]: its sub-yaw plus its table steps."""
        return self.config.sub_yaws_deg[hyp.index % self.n_sub] + self.step_deg * hyp.steps

    @functools.cached_property
    def sight(self) -> PriorSight | None:
        """What a hypothesis shows from any pose (``PriorSight``); None without meshes."""
        if self.meshes is None:
            return None
        return PriorSight(self.meshes, self.points, CameraModel.load(self.camera))

    def _shown(self, hypotheses: Sequence[Hypothesis], taken: Sequence[int]) -> np.ndarray:
        """(K, S / 8) packed: the samples of each hypothesis that the ``taken`` views see (only
        those rows of its turned masks, ``_turned_masks``)."""
        if not len(taken):
            return np.zeros((len(hypotheses), self.masks.shape[-1]), dtype=np.uint8)
        index = np.array([hyp.index for hyp in hypotheses])
        steps = np.array([hyp.steps for hyp in hypotheses])
        pose, turn = np.divmod(np.asarray(taken), self.n_turns)
        rows = pose * self.n_turns + (turn + steps[:, None]) % self.n_turns  # (K, taken)
        return np.bitwise_or.reduce(self.masks[index[:, None], rows], axis=1)

    def _cloud_seen(
        self, hypotheses: Sequence[Hypothesis], cloud: np.ndarray, reach: int
    ) -> np.ndarray:
        """(K, S / 8) packed: which samples of each hypothesis the cloud explains, kept for the
        next call with the same hypotheses and cloud (the planner's gain and the estimate)."""
        digest = _digest(cloud)
        key = (digest, reach, tuple((h.index, h.steps) for h in hypotheses))
        last = self._last_seen
        if last is not None and last[0] == key:
            return last[1]
        near = self._occupancy(cloud, reach, digest)
        placed = np.stack([self.placed(hyp) for hyp in hypotheses]).reshape(-1, 3)
        seen = np.packbits(near.covers(placed).reshape(len(hypotheses), -1), axis=1)
        self._last_seen = (key, seen)
        return seen

    def _occupancy(self, cloud: np.ndarray, reach: int, digest: bytes) -> Occupancy:
        """The cloud's dilated voxel grid, kept for the next call on the same cloud (the planner
        and the coverage estimate read one cloud per decision, at one or two reaches: a wider
        one is grown from a narrower one); ``digest``: the cloud's."""
        last = self._last_occupancy
        grids = last[1] if last is not None and last[0] == digest else {}
        near = grids.get(reach)
        if near is None:
            narrower = [g for r, g in grids.items() if r < reach <= g.margin]
            if narrower:
                base = max(narrower, key=lambda g: g.reach)
                near = base.grown(reach - base.reach)
            else:
                config = self.config if reach == self.config.seen_reach else replace(
                    self.config, seen_reach=reach)  # fmt: skip
                # one voxel more than the planner's reach: the estimate's wider one grows from it
                near = Occupancy(cloud, config, self._bound,
                                 margin=max(reach, self.config.seen_reach + 1))
            self._last_occupancy = (digest, {**grids, reach: near})
        return near

    def pose_of(self, hyp: Hypothesis) -> str:
        """The clamping pose of ``hyp``'s rendering (``PriorConfig.poses``: "side", "standing")."""
        return self.sets[hyp.index][1]

    def placed(self, hyp: Hypothesis) -> np.ndarray:
        """(S, 3) the samples of ``hyp`` as it lies (its part-and-pose turned by its yaw)."""
        yaw = (hyp.index % self.n_sub) + self.n_sub * hyp.steps
        key = (hyp.index, yaw)
        with self._placed_lock:  # the service decides on several threads with one prior
            found = self._placed.get(key)
            if found is None:
                if len(self._placed) >= 256:  # a decision reads 10; 256 keep a session's (6 MB)
                    self._placed.pop(next(iter(self._placed)))
                found = self.points[hyp.index // self.n_sub] @ self._turn[yaw]
                self._placed[key] = found
        return found

    @functools.cached_property
    def _viewable(self) -> np.ndarray:
        """(sets, S / 8) packed: the samples of each rendering that some candidate sees (a
        table turn only permutes the candidates, so it holds for every turn of a hypothesis);
        made at the first estimate, not at load (a worker starts without it)."""
        return np.bitwise_or.reduce(self.masks, axis=1)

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
        return self.split_scans(cell, centre, T_object_scans, tolerance_m)[0]

    def split_scans(
        self, cell: Cell, centre: np.ndarray, T_object_scans: Sequence[np.ndarray],
        tolerance_m: float = 0.08,
    ) -> tuple[list[int], list[np.ndarray]]:  # fmt: skip
        """The scans as the candidates they were taken from (``nearest_views``) and the poses
        of those taken off the grid (what they showed is ray cast: ``scans_shown``,
        ``expected_gain``)."""
        if not len(T_object_scans):
            return [], []
        # a candidate's camera sits at a fixed offset from the look-at centre (on the table's
        # axis): the offsets are computed once per station
        key = (np.asarray(cell.T_base_turntable).tobytes(), self.seat.tobytes())
        if self._camera_offsets[0] != key:
            zero = np.zeros(3)
            offsets = np.array([T_object_camera(cell, v, zero)[:3, 3] for v in self.views])
            self._camera_offsets = (key, offsets)
        cameras = self._camera_offsets[1] + np.asarray(centre, dtype=np.float64)
        taken, off = [], []
        for T in T_object_scans:
            distance = np.linalg.norm(cameras - np.asarray(T)[:3, 3], axis=1)
            if distance.min() <= tolerance_m:
                taken.append(int(np.argmin(distance)))
            else:
                off.append(T)
        return taken, off

    def ranking(
        self,
        points_object: np.ndarray,
        taken: Sequence[int],
        off_grid: Sequence[np.ndarray] = (),
    ) -> np.ndarray:
        """Candidate indices, best expected gain first (ties: the grid's order)."""
        return np.argsort(-self.expected_gain(points_object, taken, off_grid), kind="stable")


def _digest(cloud: np.ndarray) -> bytes:
    """A cloud's identity for the per-cloud memos (its bytes, so equal clouds share them)."""
    return hashlib.blake2b(np.ascontiguousarray(cloud).tobytes(), digest_size=16).digest()
