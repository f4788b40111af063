"""Training curves of a run (``progress.csv`` written by SB3's CSV logger) as a PNG."""

from __future__ import annotations

import csv
from pathlib import Path

from motorgen.export import atomic_write, figure_png

__all__ = ["plot_training_curves"]

# (training-episode key, held-out evaluation key or None, panel title)
_PANELS = (
    ("rollout/ep_coverage", None, "coverage Ψ [%]"),
    ("rollout/ep_scans", None, "scans per episode"),
    ("rollout/ep_rew_mean", "eval/mean_reward", "episode reward"),
)


def _column(rows: list[dict[str, str]], key: str) -> tuple[list[float], list[float]]:
    xs, ys = [], []
    for row in rows:
        if row.get(key):
            xs.append(float(row["time/total_timesteps"]))
            ys.append(float(row[key]))
    return xs, ys


def plot_training_curves(
    progress_csv: Path, png: Path, labels: dict[str, Path] | None = None
) -> None:
    """Coverage, scans and reward against environment steps; one line per run.

    Args:
        progress_csv: the run's progress.csv (ignored when ``labels`` is given).
        png: where to write the figure.
        labels: several runs to compare: label -> progress.csv.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = labels or {progress_csv.parent.name: progress_csv}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), dpi=110)
    for label, path in runs.items():
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        for ax, (train_key, eval_key, title) in zip(axes, _PANELS, strict=True):
            xs, ys = _column(rows, train_key)
            line = ax.plot(xs, ys, label=f"{label} (train)")[0]
            if eval_key:
                ex, ey = _column(rows, eval_key)
                ax.plot(ex, ey, "o--", color=line.get_color(), label=f"{label} (held-out)")
            ax.set(title=title, xlabel="environment steps")
            ax.grid(alpha=0.3)
    axes[0].axhline(90.0, color="grey", linestyle="--", linewidth=1)
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    atomic_write(png, figure_png(fig))
    plt.close(fig)
