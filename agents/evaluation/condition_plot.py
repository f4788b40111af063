"""A picture of one condition report: the scanned cloud seen from two sides, each point coloured
by the state of the component it lies on, missing components marked where the family has them
and attachments where their material is (Okabe-Ito colours and a marker shape per state, so
neither colour nor shape alone carries it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.spatial import cKDTree

from agents.common.palette import OKABE_ITO
from agents.inspection import ConditionReport
from motorgen.export import atomic_write, figure_png

__all__ = ["plot_condition"]

_STYLE = {"present": ("#BBBBBB", "."), "damaged": (OKABE_ITO[1], "D"),
          "missing": (OKABE_ITO[3], "X"), "attachment": (OKABE_ITO[0], "s"),
          "unseen": ("#666666", "o")}  # fmt: skip


def plot_condition(report: ConditionReport, cloud: np.ndarray, path: Path, title: str) -> None:
    """Write the picture of ``report`` on ``cloud`` (object frame [m]) as a PNG (atomic)."""
    cloud = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    centres = np.array([c.centre_object_m for c in report.components])
    states = [c.state for c in report.components]
    nearest = cKDTree(centres).query(cloud)[1] if len(cloud) else np.empty(0, dtype=int)
    point_state = np.array([states[k] for k in nearest])
    attached = [d for d in report.deviations if d.kind == "attachment"]
    fig = Figure(figsize=(11, 5.2))
    for k, (a, b, name) in enumerate(((0, 2, "side (x, z)"), (0, 1, "top (x, y)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        for state in ("present", "damaged"):
            at = point_state == state
            if at.any():
                colour, marker = _STYLE[state]
                size = 2 if state == "present" else 5
                ax.scatter(1e3 * cloud[at, a], 1e3 * cloud[at, b], s=size, c=colour,
                           marker=marker, label=f"scanned ({state} component)")  # fmt: skip
        for state in ("missing", "unseen", "damaged"):
            mine = [c for c in report.components if c.state == state]
            if mine:
                colour, marker = _STYLE[state]
                xy = 1e3 * np.array([c.centre_object_m for c in mine])
                ax.scatter(xy[:, a], xy[:, b], s=150, c=colour, marker=marker, edgecolors="black",
                           label=f"{state} component", zorder=3)  # fmt: skip
                for c, p in zip(mine, xy, strict=True):
                    ax.annotate(c.component, (p[a], p[b]), textcoords="offset points",
                                xytext=(6, 6), fontsize=8)  # fmt: skip
        if attached:
            colour, marker = _STYLE["attachment"]
            xy = 1e3 * np.array([d.centre_object_m for d in attached])
            ax.scatter(xy[:, a], xy[:, b], s=150, c=colour, marker=marker, edgecolors="black",
                       label="attachment", zorder=3)  # fmt: skip
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[a]} [mm]")
        ax.set_ylabel(f"{'xyz'[b]} [mm]")
        ax.set_title(name)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    tags = ", ".join(report.tags) or "nothing missing, broken or attached"
    fig.suptitle(f"{title}: {tags}", fontsize=10)
    fig.subplots_adjust(bottom=0.2)
    atomic_write(path, figure_png(fig))
