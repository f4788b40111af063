"""The figures the docs quote from result files are those files' figures: the planner's own stop
table of docs/results.md against the suite summaries it was made from (docs/data/)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "docs" / "results.md"


def _summary(name: str) -> dict[tuple[str, str], dict]:
    data = json.loads((REPO / "docs" / "data" / f"{name}.json").read_text())
    assert data["command"] in RESULTS.read_text(), f"{name}: its command is not in results.md"
    return {(r["condition"], r["agent"]): r for r in data["summary"]}


def _stop_table() -> list[list[str]]:
    text = RESULTS.read_text()
    start = text.index("| condition | oracle scans | own-stop scans |")
    rows = []
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip().strip("*") for c in re.split(r"(?<!\\)\|", line)[1:-1]])
    return rows


def _pair(cell: str) -> tuple[float, float]:
    clean, art = (float(v.strip("* ")) for v in cell.split("\\|"))
    return clean, art


@pytest.mark.parametrize("row", _stop_table(), ids=lambda r: r[0])
def test_the_stop_table_quotes_the_suite_summaries(row):
    clean, art = _summary("stop-clean"), _summary("stop-art")
    condition = "**all**" if row[0].startswith("all") else row[0]
    key = (condition, "shape_prior [estimate]")
    for column, field in ((2, "scans"), (3, "premature_pct"), (4, "estimate_error_pct"),
                          (5, "interval_pct")):  # fmt: skip
        got = _pair(row[column])
        want = tuple(float(str(s[key][field]).split(" ")[0]) for s in (clean, art))
        assert got == pytest.approx(want, abs=1e-9), (row[0], field)
    oracle = _pair(row[1])
    want = tuple(float(s[key]["oracle_scans"].split(" ")[0]) for s in (clean, art))
    assert oracle == pytest.approx(want), (row[0], "oracle_scans")


def test_the_table_has_every_condition_and_the_total():
    names = [r[0] for r in _stop_table()]
    assert len(names) == 10 and names[-1].startswith("all")


def _condition_rows() -> list[list[str]]:
    text = RESULTS.read_text()
    start = text.index("| tag | parts (clean \\| artefacts) | precision % | recall % |")
    rows = []
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip().strip("*`") for c in re.split(r"(?<!\\)\|", line)[1:-1]])
    return rows


def _scores(name: str) -> dict:
    data = json.loads((REPO / "docs" / "data" / f"{name}.json").read_text())
    assert data["command"] in RESULTS.read_text(), f"{name}: its command is not in results.md"
    return data["all"]


def _percent(value) -> str:
    return "-" if value is None else f"{100 * value:.0f}"


@pytest.mark.parametrize("row", _condition_rows(), ids=lambda r: r[0])
def test_the_condition_table_quotes_the_scores(row):
    clean, art = _scores("condition-clean"), _scores("condition-art")
    tag = row[0]
    assert row[1] == f"{clean[tag]['parts']} \\| {art[tag]['parts']}"
    assert row[2] == f"{_percent(clean[tag]['precision'])} \\| {_percent(art[tag]['precision'])}"
    assert row[3] == f"{_percent(clean[tag]['recall'])} \\| {_percent(art[tag]['recall'])}"


def test_the_condition_table_has_every_tag():
    from agents.evaluation.condition_metrics import TAGS

    assert [r[0] for r in _condition_rows()] == list(TAGS)
