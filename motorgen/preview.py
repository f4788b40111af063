"""Shaded PNG renderings of motors (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import trimesh
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from motorgen.export import atomic_write, figure_png

_LIGHT = np.array([-0.4, -0.6, 0.7]) / np.linalg.norm([-0.4, -0.6, 0.7])
_BASE_RGB = np.array([0.62, 0.66, 0.72])


def _draw(ax: plt.Axes, mesh: trimesh.Trimesh, title: str) -> None:
    triangles = mesh.vertices[mesh.faces]
    shade = 0.35 + 0.65 * np.clip(mesh.face_normals @ _LIGHT, 0.0, 1.0)
    colors = np.clip(shade[:, None] * _BASE_RGB, 0, 1)
    ax.add_collection3d(Poly3DCollection(triangles, facecolors=colors, edgecolors="none"))
    lo, hi = mesh.bounds
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=22, azim=-60)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.set_title(title)


def render(meshes: Sequence[trimesh.Trimesh], titles: Sequence[str], path: Path) -> None:
    """Render meshes side by side into one PNG.

    Args:
        meshes: Motors in the object frame [mm].
        titles: One title per mesh.
        path: Output PNG file (written through a temporary file).
    """
    fig = plt.figure(figsize=(6 * len(meshes), 6), dpi=110)
    for i, (mesh, title) in enumerate(zip(meshes, titles, strict=True)):
        _draw(fig.add_subplot(1, len(meshes), i + 1, projection="3d"), mesh, title)
    fig.tight_layout()
    atomic_write(path, figure_png(fig))
    plt.close(fig)


def preview(out: Path, motor: str, path: Path) -> None:
    """Render ``out/<motor>.stl`` to a PNG.

    Args:
        out: Output folder of a run.
        motor: Motor id, e.g. ``motor_0007``.
        path: PNG to write.
    """
    mesh = trimesh.load(out / f"{motor}.stl", force="mesh")
    render([mesh], [motor], path)
