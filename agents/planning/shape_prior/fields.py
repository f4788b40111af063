"""The lookups that make a shape prior fast: each part-and-pose's distance field, and the
occupied voxels of a cloud."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from agents.planning.shape_prior.config import PriorConfig

__all__ = ["CoarseScreen", "DistanceFields", "Occupancy", "in_grid"]


def in_grid(at: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(...,) bool: which (..., 3) int32 lattice indices lie in [0, n) along every axis.

    One unsigned comparison per axis (a negative index reads as a huge one), not ``np.all`` over
    a last axis of 3: on the samples of a decision's hypotheses that reduction was ~1 ms of it.
    """
    index = np.asarray(at, dtype=np.int32).view(np.uint32)
    limit = np.asarray(n).astype(np.uint32)
    inside = index[..., 0] < limit[..., 0]
    inside &= index[..., 1] < limit[..., 1]
    inside &= index[..., 2] < limit[..., 2]
    return inside


class DistanceFields(NamedTuple):
    """Each part-and-pose's distance to its nearest sample, clipped, at the corners of a voxel
    lattice that all of them share (so one cloud voxelised once indexes every field).

    ``values`` holds the fields one after the other, C order, in 1/255ths of the clip distance;
    field g starts at ``offsets[g]``, spans ``shape[g]`` corners and its first corner is lattice
    point ``origin[g]`` (x voxel = metres)."""

    values: np.ndarray
    origin: np.ndarray
    shape: np.ndarray

    @property
    def offsets(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.shape.prod(axis=1))[:-1]]).astype(np.int64)

    @classmethod
    def of(cls, samples: np.ndarray, voxel_m: float, clip_m: float) -> DistanceFields:
        """The fields of (G, S, 3) samples: exact distances at the corners (a k-d tree query)."""
        values, origins, shapes = [], [], []
        for points in np.asarray(samples, dtype=np.float64):
            lo = np.floor((points.min(axis=0) - clip_m) / voxel_m).astype(np.int64)
            hi = np.ceil((points.max(axis=0) + clip_m) / voxel_m).astype(np.int64)
            shape = hi - lo + 1
            axes = [voxel_m * (lo[i] + np.arange(shape[i])) for i in range(3)]
            corners = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            d = cKDTree(points).query(corners, distance_upper_bound=clip_m)[0]
            values.append(np.rint(np.minimum(d, clip_m) * (255.0 / clip_m)).astype(np.uint8))
            origins.append(lo)
            shapes.append(shape)
        return cls(np.concatenate(values), np.array(origins, np.int32), np.array(shapes, np.int32))


class CoarseScreen:
    """Every distance field on one coarse lattice (every ``stride``-th corner) over all of them,
    255 outside a field: the screen indexes all fields with one array.

    Args:
        fields: the part-and-pose fields.
        stride: corners of a field per coarse corner, along each axis.
    """

    def __init__(self, fields: DistanceFields, stride: int) -> None:
        self.stride, f = stride, fields
        lo = f.origin.min(axis=0) // stride
        hi = -(-(f.origin + f.shape - 1).max(axis=0) // stride)
        n = hi - lo + 1
        coarse = np.full((len(f.shape), *n), 255, dtype=np.uint8)
        for g, (origin, shape, offset) in enumerate(zip(f.origin, f.shape, f.offsets,
                                                        strict=True)):  # fmt: skip
            field_g = f.values[offset : offset + shape.prod()].reshape(shape)
            coarse_at, fine_at = [], []
            for axis in range(3):
                c = np.arange(n[axis])
                fine = stride * (lo[axis] + c) - origin[axis]
                inside = (fine >= 0) & (fine < shape[axis])
                coarse_at.append(c[inside])
                fine_at.append(fine[inside])
            coarse[g][np.ix_(*coarse_at)] = field_g[np.ix_(*fine_at)]
        self.values = coarse.reshape(len(f.shape), -1)  # (G, coarse corners)
        self.origin = np.stack([lo, n])  # the first coarse corner and the corners per axis

    def mean_distances(self, unturned: np.ndarray, voxel_m: float) -> np.ndarray:
        """(G, yaws) mean clipped distance of (yaws, m, 3) points on the coarse lattice (nearest
        corner), in 1/255ths of the clip; ``voxel_m``: the fields' corner spacing [m]."""
        lo, n = self.origin
        step = voxel_m * self.stride
        at = np.rint(unturned / step).astype(np.int32) - lo.astype(np.int32)
        inside = in_grid(at, n)
        flat = np.where(inside, (at[..., 0] * n[1] + at[..., 1]) * n[2] + at[..., 2], 0)
        values = self.values[:, flat]  # (G, yaws, m)
        values[:, ~inside] = 255
        return values.mean(axis=-1, dtype=np.float32)


class Occupancy:
    """The voxels (``seen_voxel_m``) within ``seen_reach`` voxels, along each axis, of an
    observed point: a sample in one of them is explained by the cloud.

    Points beyond ``bound`` (the library's reach plus the margin) explain no sample and are
    left out, so a stray point cannot make the grid large. ``margin`` (at least the reach):
    empty voxels kept around the points, so that ``grown`` can widen the reach up to it without
    voxelising the cloud again.
    """

    def __init__(
        self, cloud: np.ndarray, config: PriorConfig, bound: tuple[float, float, float],
        margin: int = 0,
    ) -> None:  # fmt: skip
        self.voxel, self.reach = config.seen_voxel_m, config.seen_reach
        self.margin = m = max(margin, self.reach)
        radius, z_lo, z_hi = bound
        near = cloud[(np.hypot(cloud[:, 0], cloud[:, 1]) <= radius)
                     & (cloud[:, 2] >= z_lo) & (cloud[:, 2] <= z_hi)]  # fmt: skip
        at = np.floor(near / self.voxel).astype(np.int32)
        self.lo = (at.min(axis=0) if len(at) else np.zeros(3, np.int32)) - m
        at -= self.lo
        self.n = (at.max(axis=0) if len(at) else np.zeros(3, np.int32)) + m + 1
        grid = np.zeros(tuple(self.n), dtype=bool)
        grid[at[:, 0], at[:, 1], at[:, 2]] = True
        self.flat = _dilated(grid, self.reach)

    def grown(self, by: int) -> Occupancy:
        """The same cloud's occupancy at ``reach + by`` (within the margin), from this one."""
        if by < 0 or self.reach + by > self.margin:
            raise ValueError(f"reach {self.reach} + {by} exceeds the margin {self.margin}")
        wider = object.__new__(Occupancy)
        wider.voxel, wider.reach, wider.margin = self.voxel, self.reach + by, self.margin
        wider.lo, wider.n = self.lo, self.n
        wider.flat = _dilated(self.flat.reshape(tuple(self.n)).copy(), by)
        return wider

    def covers(self, points: np.ndarray) -> np.ndarray:
        """(S,) bool: which of (S, 3) points lie in a voxel near the cloud."""
        at = np.floor(points * np.float32(1.0 / self.voxel)).astype(np.int32) - self.lo
        inside = in_grid(at, self.n)
        flat = (at[:, 0] * self.n[1] + at[:, 1]) * self.n[2] + at[:, 2]
        return self.flat[np.where(inside, flat, 0)] & inside


def _dilated(grid: np.ndarray, r: int) -> np.ndarray:
    """The flat ``grid`` dilated in place by ``r`` along each axis in turn: a (2r + 1)^3 cube.
    Along z first, on the flat grid: every set voxel lies >= r voxels inside every side (the
    margin), so a flat shift by <= r stays in its z row, and the contiguous shifts are ~10x
    faster than strided ones along z."""
    flat = grid.reshape(-1)
    _dilate(flat, r, 0)
    for axis in (1, 0):
        _dilate(grid, r, axis)
    return flat


def _dilate(grid: np.ndarray, r: int, axis: int) -> None:
    """OR ``grid`` in place with itself shifted by 1..``r`` both ways along ``axis``."""
    src = grid.copy()
    for shift in range(1, r + 1):
        ahead, behind = [slice(None)] * grid.ndim, [slice(None)] * grid.ndim
        ahead[axis], behind[axis] = slice(shift, None), slice(None, -shift)
        grid[tuple(ahead)] |= src[tuple(behind)]
        grid[tuple(behind)] |= src[tuple(ahead)]
