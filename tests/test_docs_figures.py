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


PPO_SECTION = "### Beside a PPO policy: what an off-grid scan showed, ray cast"
# (section the table follows or None: the first, data files clean and artefacts, agent row)
STOP_TABLES = {
    "shape_prior": (None, ("stop-clean", "stop-art"), "shape_prior [estimate]"),
    "ppo": (PPO_SECTION, ("stop-ppo-clean", "stop-ppo-art"), "ppo_dense_3t1r [estimate]"),
}


def _table_rows(header: str, after: str | None = None, strip: str = "*") -> list[list[str]]:
    """The cells of the rows of the table under ``header`` (the first after ``after``)."""
    text = RESULTS.read_text()
    start = text.index(header, text.index(after) if after else 0)
    rows = []
    for line in text[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip().strip(strip) for c in re.split(r"(?<!\\)\|", line)[1:-1]])
    return rows


def _stop_table(section: str | None = None) -> list[list[str]]:
    return _table_rows("| condition | oracle scans | own-stop scans |", section)


def _pair(cell: str) -> tuple[float, float]:
    clean, art = (float(v.strip("* ")) for v in cell.split("\\|"))
    return clean, art


_ROWS = [(name, row) for name, (section, _, _) in STOP_TABLES.items()
         for row in _stop_table(section)]  # fmt: skip


@pytest.mark.parametrize("table,row", _ROWS, ids=lambda r: r if isinstance(r, str) else r[0])
def test_the_stop_tables_quote_the_suite_summaries(table, row):
    _, (clean_name, art_name), agent = STOP_TABLES[table]
    clean, art = _summary(clean_name), _summary(art_name)
    condition = "**all**" if row[0].startswith("all") else row[0]
    key = (condition, agent)
    for column, field in ((2, "scans"), (3, "premature_pct"), (4, "estimate_error_pct"),
                          (5, "interval_pct")):  # fmt: skip
        got = _pair(row[column])
        want = tuple(float(str(s[key][field]).split(" ")[0]) for s in (clean, art))
        assert got == pytest.approx(want, abs=1e-9), (row[0], field)
    oracle = _pair(row[1])
    want = tuple(float(s[key]["oracle_scans"].split(" ")[0]) for s in (clean, art))
    assert oracle == pytest.approx(want), (row[0], "oracle_scans")


@pytest.mark.parametrize("table", list(STOP_TABLES))
def test_each_stop_table_has_every_condition_and_the_total(table):
    names = [r[0] for r in _stop_table(STOP_TABLES[table][0])]
    assert len(names) == 10 and names[-1].startswith("all")


def _condition_rows() -> list[list[str]]:
    return _table_rows("| tag | parts (clean \\| artefacts) | precision % | recall % |",
                       strip="*`")  # fmt: skip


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


def _planner_rows() -> list[list[str]]:
    return _table_rows("| condition | default (shape prior) | before the move ends | set cover")


def _cell(r: dict) -> str:
    scans = r["scans"].split(" ")[0]
    if r["success_pct"] != "100":
        scans += f" ({r['success_pct']} %)"
    return f"{scans} / {r['cycle_s'].split(' ')[0]}"


@pytest.mark.parametrize("row", _planner_rows(), ids=lambda r: r[0])
def test_the_planner_table_quotes_the_suites(row):
    suite, before = _summary("suite-all"), _summary("stop-clean")
    condition = "**all**" if row[0].startswith("all") else row[0]
    assert row[1] == _cell(suite[(condition, "shape_prior")])
    assert row[2] == _cell(before[(condition, "shape_prior")])
    for cell, agent in zip(row[3:], ("setcover", "optimal", "fixed", "ppo_dense_3t1r"),
                           strict=True):  # fmt: skip
        assert cell == _cell(suite[(condition, agent)]), (row[0], agent)


def _confidence_rows() -> list[list[str]]:
    return _table_rows("| confidence | own-stop scans | premature % | premature on |", strip="")


@pytest.mark.parametrize("row", _confidence_rows(), ids=lambda r: r[0])
def test_the_confidence_table_quotes_the_suites(row):
    confidence = row[0].split(" ")[0]
    name, agent = (("stop-clean", "shape_prior [estimate]") if "default" in row[0] else
                   ("stop-confidence", f"shape_prior [estimate@{confidence}]"))  # fmt: skip
    r = _summary(name)[("**all**", agent)]
    assert row[1] == r["scans"].split(" ")[0] and row[2] == r["premature_pct"], row
