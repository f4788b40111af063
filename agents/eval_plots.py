"""The headline metric of ``vpp-eval`` as a picture: how many scans each part needed.

Mean and spread hide what an operator plans for (the worst parts, the parts that never reach
the goal), so the plot shows the whole distribution: for each planner, the share of episodes
that reached the goal after 1, 2, ... scans, and the share that never did. Records that carry a
``condition`` (the returns suites) get one panel per condition.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from motorgen.export import atomic_write, figure_png

__all__ = ["COLOURS", "NOT_REACHED", "plot_scans_needed", "scans_needed"]

NOT_REACHED = "not reached"
# Okabe-Ito: told apart under every common colour-vision deficiency
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#F0E442", "#000000")


def _condition(record: Any) -> str:
    # records of suites without conditions have no such field: they form one group
    return str(getattr(record, "condition", "") or "all parts")


def scans_needed(records: Sequence[Any]) -> dict[tuple[str, str], Counter]:
    """Per (condition, planner): how many episodes needed each number of scans.

    Args:
        records: evaluation episodes (``agents.evaluate.EpisodeRecord``: agent, scans, success).

    Returns:
        {(condition, agent): Counter {scans (int) or NOT_REACHED: episodes}}.
    """
    out: dict[tuple[str, str], Counter] = {}
    for r in records:
        key = (_condition(r), r.agent)
        out.setdefault(key, Counter())[int(r.scans) if r.success else NOT_REACHED] += 1
    return out


def _reached_text(counts: Counter) -> str:
    reached = sum(v for k, v in counts.items() if k != NOT_REACHED)
    if not reached:
        return "never reached the goal"
    scans = sum(k * v for k, v in counts.items() if k != NOT_REACHED)
    return f"{reached} reached the goal, in {scans / reached:.2f} scans on average"


def plot_scans_needed(
    records: Sequence[Any], path: str | Path, goal_pct: float = 90.0, basis: str = "coverable"
) -> Path:
    """Write a PNG of the scans-needed distribution per planner (one panel per condition).

    Args:
        records: evaluation episodes.
        path: output PNG (atomic).
        goal_pct: the goal the episodes ran to [%], for the axis label.
        basis: what the goal is a percentage of: "coverable" or "surface".

    Returns:
        The path written.
    """
    table = scans_needed(records)
    conditions = list(dict.fromkeys(c for c, _ in table))
    agents = list(dict.fromkeys(a for _, a in table))
    most = max((k for c in table.values() for k in c if k != NOT_REACHED), default=1)
    bins: list[int | str] = [*range(1, most + 1), NOT_REACHED]
    fig = Figure(figsize=(5.0 + 0.5 * len(bins), 1.0 + 3.4 * len(conditions)), dpi=120)
    axes = fig.subplots(len(conditions), 1, squeeze=False)[:, 0]
    width = 0.8 / len(agents)
    x = np.arange(len(bins))
    for ax, condition in zip(axes, conditions, strict=True):
        for k, agent in enumerate(agents):
            counts = table.get((condition, agent), Counter())
            n = sum(counts.values())
            if not n:
                continue
            share = np.array([100.0 * counts[b] / n for b in bins])
            ax.bar(
                x + (k - (len(agents) - 1) / 2) * width,
                share,
                width,
                label=f"{agent}: {n} episodes, {_reached_text(counts)}",
                color=COLOURS[k % len(COLOURS)],
            )
        ax.set_xticks(x, [str(b) for b in bins])
        # headroom above 100 % keeps the legend off the bars
        ax.set(ylabel="episodes [%]", ylim=(0, 100 + 9 * len(agents)), title=condition)
        ax.set_yticks(range(0, 101, 20))
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", frameon=False)
    of = {"coverable": "the coverable surface", "surface": "the whole surface"}[basis]
    axes[-1].set_xlabel(f"scans needed to cover {goal_pct:g} % of {of}")
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, figure_png(fig))
    return path
