"""A picture of coverage: surface samples coloured covered / not covered, and the cameras."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from agents.scanner.coverage import Coverage
from motorgen.export import atomic_write, figure_png

_COVERED, _MISSED, _CAMERA, _OCCLUDER = "#2ca02c", "#d62728", "#1f77b4", "#9a9a9a"
# (elevation, azimuth) [deg] of the two close-ups: from above-front and from below-back.
_CLOSE_UPS = ((30.0, -60.0), (-25.0, 120.0))


def render_coverage(
    coverage: Coverage,
    T_object_cameras: list[np.ndarray],
    path: str | Path,
    occluders: trimesh.Trimesh | None = None,
    title: str = "",
) -> Path:
    """Write a PNG: two close-ups of the part coloured by coverage, and the cameras around it.

    The close-ups draw only the samples whose normals face the viewer (a back-face cull), so the
    far side does not show through. Everything is in the object frame.

    Args:
        coverage: the coverage model after the acquisitions.
        T_object_cameras: the camera poses of the acquisitions [m].
        path: output PNG path (written atomically).
        occluders: occluder mesh to draw, or None.
        title: figure title; Psi and the view count are appended.

    Returns:
        The path written.
    """
    path = Path(path)
    # A bare Figure renders with Agg and never touches pyplot's global state.
    fig = Figure(figsize=(16, 5.5), dpi=110)
    part = _limits(coverage.points)
    for i, (elev, azim) in enumerate(_CLOSE_UPS):
        ax = fig.add_subplot(1, 3, i + 1, projection="3d")
        _draw_samples(ax, coverage, _eye_direction(elev, azim))
        if occluders is not None:
            _draw_mesh(ax, occluders)
        _frame(ax, part, elev, azim, f"part, elev {elev:.0f} deg azim {azim:.0f} deg")
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    _draw_samples(ax, coverage, _eye_direction(30.0, -60.0))
    if occluders is not None:
        _draw_mesh(ax, occluders)
    _draw_cameras(ax, T_object_cameras)
    everything = np.concatenate([coverage.points, *(T[None, :3, 3] for T in T_object_cameras)])
    _frame(ax, _limits(everything), 30.0, -60.0, "cameras (object frame)")
    handles = [
        Line2D([], [], ls="", marker="o", c=_COVERED, label="covered"),
        Line2D([], [], ls="", marker="o", c=_MISSED, label="not covered"),
        Line2D([], [], ls="", marker="s", c=_OCCLUDER, label="clamp"),
        Line2D([], [], ls="-", marker="^", c=_CAMERA, label="camera, optical axis"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=4)
    n = len(T_object_cameras)
    fig.suptitle(f"{title}  Psi = {coverage.percent:.1f} % after {n} views")
    atomic_write(path, figure_png(fig))
    return path


def _eye_direction(elev_deg: float, azim_deg: float) -> np.ndarray:
    e, a = np.radians(elev_deg), np.radians(azim_deg)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _draw_samples(ax: Axes, coverage: Coverage, eye: np.ndarray) -> None:
    facing = coverage.normals @ eye > 0.0
    for mask, colour in ((coverage.covered, _COVERED), (~coverage.covered, _MISSED)):
        p = coverage.points[facing & mask]
        ax.scatter(*p.T, s=0.8, c=colour, depthshade=False, linewidths=0)


def _draw_mesh(ax: Axes, mesh: trimesh.Trimesh) -> None:
    faces = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    ax.add_collection3d(Poly3DCollection(faces, facecolor=_OCCLUDER, alpha=0.25, edgecolor="none"))


def _draw_cameras(ax: Axes, T_object_cameras: list[np.ndarray]) -> None:
    for T in T_object_cameras:
        origin, tip = T[:3, 3], T[:3, 3] + 0.12 * T[:3, 2]
        ax.scatter(*origin, s=18, c=_CAMERA, marker="^")
        ax.plot(*np.stack([origin, tip]).T, c=_CAMERA, lw=0.8)


def _limits(points: np.ndarray) -> np.ndarray:
    """Cube-shaped (3, 2) axis limits around the points, so the aspect is true."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, 0.55 * float(np.max(hi - lo))
    return np.stack([centre - half, centre + half], axis=1)


def _frame(ax: Axes, limits: np.ndarray, elev: float, azim: float, title: str) -> None:
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title, fontsize=9)
