"""How right the condition reports were: precision and recall per tag against the manifests."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from motorgen.conditions import DEFECT_TABLE

__all__ = ["TAGS", "condition_metrics", "condition_table", "tag_counts", "tag_scores"]

TAGS: tuple[str, ...] = tuple(spec.tag for spec in DEFECT_TABLE)


def tag_counts(said: Sequence[Sequence[str]], truth: Sequence[Sequence[str]]) -> dict[str, dict]:
    """Per tag: true positives, false positives and false negatives over the parts."""
    counts = {t: {"tp": 0, "fp": 0, "fn": 0} for t in TAGS}
    for s, t in zip(said, truth, strict=True):
        for tag in TAGS:
            got, real = tag in s, tag in t
            key = "tp" if got and real else "fp" if got else "fn" if real else None
            if key is not None:
                counts[tag][key] += 1
    return counts


def tag_scores(
    said: Sequence[Sequence[str]], truth: Sequence[Sequence[str]]
) -> dict[str, dict[str, Any]]:
    """Per tag over the parts: ``parts`` (with the tag), ``said``, ``precision`` and ``recall``
    (None where undefined: nothing said, no such part)."""
    counts = tag_counts(said, truth)
    out = {}
    for tag, c in counts.items():
        said, real = c["tp"] + c["fp"], c["tp"] + c["fn"]
        out[tag] = {"parts": real, "said": said,
                    "precision": round(c["tp"] / said, 3) if said else None,
                    "recall": round(c["tp"] / real, 3) if real else None}  # fmt: skip
    return out


def condition_metrics(records: Sequence[Any]) -> dict[str, dict[str, Any]]:
    """``tag_scores`` over the episodes with a report and a manifest."""
    rs = [r for r in records if r.condition_tags is not None and r.true_tags is not None]
    return tag_scores([r.condition_tags for r in rs], [r.true_tags for r in rs])


def condition_table(rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table of the summary rows' ``condition`` metrics: one line per agent and tag
    that occurred or was said."""
    lines = ["| agent | tag | parts | said | precision | recall |", "|---|---|---|---|---|---|"]
    for row in rows:
        for tag, m in row.get("condition", {}).items():
            if m["parts"] or m["said"]:
                p = "-" if m["precision"] is None else f"{100 * m['precision']:.0f} %"
                r = "-" if m["recall"] is None else f"{100 * m['recall']:.0f} %"
                lines.append(f"| {row['agent']} | {tag} | {m['parts']} | {m['said']} | {p} | {r} |")
    return "\n".join(lines)
