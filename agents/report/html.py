"""The inspection report: one self-contained HTML page per run or session, readable offline.

Why plotly: its offline HTML embeds plotly.js in the page (``include_plotlyjs=True``, ~4.6 MB),
so the page needs no CDN and no server, yet gives a rotatable WebGL view of a 100k-face mesh
with per-face colours and ordinary zoomable plots, from Python, with one well-kept dependency.
The script is embedded once; every further figure reuses it.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import plotly.graph_objects as go
import trimesh
from plotly.subplots import make_subplots

from agents.common.palette import OKABE_ITO
from agents.report.run import RunRecord, RunRecordError
from agents.scanner.coverage_classes import CLASS_COLOURS, CLASS_LABELS
from motorgen.export import atomic_write

__all__ = ["TABLE_FIELDS", "build_report"]

# (field of ScanRecord, column header, format): the per-scan table, in this order
TABLE_FIELDS = (
    ("scan", "scan", "{:d}"),
    ("coverage_pct", "coverage [% of coverable]", "{:.1f}"),
    ("surface_pct", "coverage [% of surface]", "{:.1f}"),
    ("new_pct", "new coverage [% of coverable]", "{:.1f}"),
    ("turntable_deg", "table [deg]", "{:.1f}"),
    ("path_s", "path time [s]", "{:.2f}"),
    ("decision_ms", "decision time [ms]", "{:.1f}"),
    ("fallback", "fallback", "{}"),
)
_CAMERA, _PATH = "#1A1A1A", "#CC79A7"
# the condition report's marks (Okabe-Ito, and a symbol each, so colour alone tells nothing)
_MARKS = {"missing": (OKABE_ITO[3], "x"), "damaged": (OKABE_ITO[1], "diamond"),
          "attachment": (OKABE_ITO[0], "square"), "unseen": ("#999999", "circle-open")}  # fmt: skip


def _trace3d(points: np.ndarray, name: str, mode: str = "lines", **style) -> go.Scatter3d:
    return go.Scatter3d(
        x=points[:, 0], y=points[:, 1], z=points[:, 2], mode=mode, name=name, **style
    )


def _part_view(run: RunRecord, mesh: trimesh.Trimesh) -> go.Figure:
    """The part coloured by coverage class, the cameras numbered, and the camera's path."""
    classes = run.classes()
    if len(classes) != len(mesh.faces):
        raise RunRecordError(
            f"{run.motor_id}: {len(classes)} face classes but the part has {len(mesh.faces)} faces"
        )
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    fig = go.Figure(
        go.Mesh3d(
            x=v[:, 0],
            y=v[:, 1],
            z=v[:, 2],
            i=f[:, 0],
            j=f[:, 1],
            k=f[:, 2],
            facecolor=np.array(CLASS_COLOURS)[classes],
            flatshading=True,
            name="part",
            hoverinfo="skip",
            lighting={"ambient": 0.75, "diffuse": 0.45, "specular": 0.0},
        )
    )
    if run.scans:
        T = np.array([s.T_object_camera for s in run.scans])
        origin, axis = T[:, :3, 3], T[:, :3, 2]
        fig.add_trace(
            _trace3d(
                origin,
                "views (scan order)",
                mode="markers+text",
                text=[str(s.scan) for s in run.scans],
                marker={"size": 5, "color": _CAMERA},
            )
        )
        gap = np.full_like(origin, np.nan)  # NaN rows break a line trace into segments
        axes = np.stack([origin, origin + 0.12 * axis, gap], axis=1).reshape(-1, 3)
        fig.add_trace(_trace3d(axes, "optical axes", line={"color": _CAMERA, "width": 3}))
    path = [p for s in run.scans for p in (*s.camera_path_m, (np.nan,) * 3)]
    if path:
        fig.add_trace(
            _trace3d(
                np.array(path, dtype=float),
                "camera path of the arm",
                line={"color": _PATH, "width": 4},
            )
        )
    for trace in _condition_marks(run):
        fig.add_trace(trace)
    fig.update_layout(
        scene=_zoomed_scene(v, run),
        height=620,
        margin={"l": 0, "r": 0, "t": 30, "b": 0},
        title="object frame; drag to rotate, scroll to zoom",
        legend={"x": 0.0, "y": 1.0},
    )
    return fig


def _condition_marks(run: RunRecord) -> list[go.Scatter3d]:
    """One marker trace per kind of finding of the condition report: missing, damaged and unseen
    components at their centres, attachments at their material's centre."""
    report = run.condition_report
    if not report:
        return []
    found: dict[str, list[tuple[list[float], str]]] = {k: [] for k in _MARKS}
    for c in report["components"]:
        if c["state"] in ("missing", "damaged", "unseen"):
            found[c["state"]].append((c["centre_object_m"], f"{c['component']} {c['state']}"))
    for d in report["deviations"]:
        if d["kind"] == "attachment":
            found["attachment"].append((d["centre_object_m"], f"{d['tag']} ({d['size_mm']} mm)"))
    traces = []
    for kind, marks in found.items():
        if marks:
            colour, symbol = _MARKS[kind]
            traces.append(_trace3d(np.array([m[0] for m in marks], dtype=float), kind,
                                   mode="markers+text", text=[m[1] for m in marks],
                                   marker={"size": 9, "color": colour, "symbol": symbol,
                                           "line": {"color": "#000000", "width": 1}}))  # fmt: skip
    return traces


def _condition_table(run: RunRecord) -> str:
    """The condition report as a table: each component's state and confidence, the tags said."""
    report = run.condition_report
    if not report:
        return ""
    rows = "".join(
        f'<tr data-component="{html.escape(c["component"])}"><td>{html.escape(c["component"])}'
        f'</td><td data-field="state">{html.escape(c["state"])}</td>'
        f"<td>{100 * c['confidence']:.0f} %</td><td>{100 * c['looked']:.0f} %</td></tr>"
        for c in report["components"]
    )
    tags = ", ".join(report["tags"]) or "none"
    return (f'<h3>Condition from the scans</h3><p class="condition-tags">Tags said: '
            f"{html.escape(tags)} (intact reference {html.escape(str(report['reference']['name']))}"
            f", fit {report['reference']['fit_mm']} mm)</p><table class=\"scans condition\">"
            "<tr><th>component</th><th>state</th><th>confidence</th><th>looked at</th></tr>"
            f"{rows}</table>")  # fmt: skip


def _zoomed_scene(vertices: np.ndarray, run: RunRecord) -> dict:
    """Axes around the part and the views with true proportions; the arm's path may leave it."""
    points = np.concatenate([vertices, *([np.array(s.T_object_camera)[:3, 3]] for s in run.scans)])
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo))
    lo, hi = lo - pad, hi + pad
    ratio = (hi - lo) / float(np.max(hi - lo))
    axes = {
        f"{name}axis": {"range": [float(a), float(b)], "title": f"{name} [m]"}
        for name, a, b in zip("xyz", lo, hi, strict=True)
    }
    return {
        "aspectmode": "manual",
        "aspectratio": dict(zip("xyz", map(float, ratio), strict=True)),
        **axes,
    }


def _plots(run: RunRecord) -> go.Figure:
    """Coverage after each scan on both bases, the new coverage, path and decision times."""
    scans = [s.scan for s in run.scans]
    titles = (
        "coverage after each scan [%]",
        "new coverage [% of coverable]",
        "path time [s]",
        "decision time [ms]",
    )
    fig = make_subplots(rows=1, cols=4, subplot_titles=titles)
    for (field, name), colour in zip(
        (("coverage_pct", "% of coverable surface"), ("surface_pct", "% of whole surface")),
        OKABE_ITO, strict=False,
    ):  # fmt: skip
        y = [getattr(s, field) for s in run.scans]
        fig.add_trace(go.Scatter(x=scans, y=y, name=name, mode="lines+markers",
                                 line={"color": colour}), 1, 1)  # fmt: skip
    estimated = [s for s in run.scans if s.estimate is not None]
    if estimated:  # the planner's own estimate against the truth
        value = [s.estimate[0] for s in estimated]
        fig.add_trace(go.Scatter(
            x=[s.scan for s in estimated], y=value, name="estimated (90 % interval)",
            mode="markers", marker={"color": OKABE_ITO[2], "symbol": "diamond"},
            error_y={"type": "data", "symmetric": False,
                     "array": [s.estimate[2] - v for s, v in zip(estimated, value, strict=True)],
                     "arrayminus": [v - s.estimate[1]
                                    for s, v in zip(estimated, value, strict=True)]},
        ), 1, 1)  # fmt: skip
    fig.add_hline(
        y=run.goal_pct,
        line_dash="dash",
        line_color="grey",
        row=1,
        col=1,
        annotation_text=f"goal {run.goal_pct:g} % of coverable",
    )
    for col, (field, name) in enumerate(
        (("new_pct", "new coverage"), ("path_s", "path time"), ("decision_ms", "decision time")),
        start=2,
    ):
        y = [getattr(s, field) for s in run.scans]
        fig.add_trace(go.Bar(x=scans, y=y, name=name, showlegend=False), 1, col)
    fig.update_xaxes(title_text="scan", dtick=1)
    fig.update_yaxes(range=[0, 100], row=1, col=1)
    fig.update_layout(
        height=380,
        margin={"l": 40, "r": 10, "t": 40, "b": 40},
        legend={"orientation": "h", "y": -0.25},
    )
    return fig


def _table(run: RunRecord) -> str:
    head = "".join(f"<th>{html.escape(title)}</th>" for _, title, _ in TABLE_FIELDS)
    rows = []
    for s in run.scans:
        cells = "".join(
            f'<td data-field="{name}">{fmt.format(getattr(s, name))}</td>'
            for name, _, fmt in TABLE_FIELDS
        )
        rows.append(f"<tr>{cells}</tr>")
    return f'<table class="scans"><tr>{head}</tr>{"".join(rows)}</table>'


def _legend() -> str:
    swatches = "".join(
        f'<span class="sw" style="background:{c}"></span>{html.escape(label)} &nbsp; '
        for c, label in zip(CLASS_COLOURS, CLASS_LABELS, strict=True)
    )
    return f"<p>{swatches}</p>"


def _section(run: RunRecord, mesh: trimesh.Trimesh, include_js: bool) -> str:
    last = run.scans[-1] if run.scans else None
    summary = (
        f"{len(run.scans)} scans by <b>{html.escape(run.planner)}</b>; {html.escape(run.stopped)}."
        + (
            f" Final coverage {last.coverage_pct:.1f} % of the coverable surface ="
            f" {last.surface_pct:.1f} % of the whole surface."
            if last
            else ""
        )
        + f" Coverable from the view sector: {run.coverable_pct:.1f} % of the whole surface."
        + (f" Condition: {html.escape(run.condition)}." if run.condition else "")
    )
    view = _part_view(run, mesh).to_html(
        full_html=False, include_plotlyjs=include_js, div_id=f"view-{run.motor_id}"
    )
    plots = _plots(run).to_html(
        full_html=False, include_plotlyjs=False, div_id=f"plots-{run.motor_id}"
    )
    return (
        f'<section class="run" id="run-{html.escape(run.motor_id)}">'
        f"<h2>{html.escape(run.motor_id)}</h2><p>{summary}</p>{_legend()}"
        f'<div class="view">{view}</div>{_condition_table(run)}{_table(run)}{plots}</section>'
    )


_STYLE = """body{font-family:sans-serif;margin:1.5em;color:#222}
table.scans{border-collapse:collapse;margin:1em 0}
table.scans td,table.scans th{border:1px solid #bbb;padding:3px 8px;text-align:right}
.sw{display:inline-block;width:1em;height:1em;margin-right:.3em;vertical-align:middle}"""


def build_report(runs: Sequence[tuple[RunRecord, Path]], path: str | Path, title: str) -> Path:
    """Write the report of one or more runs as a single offline HTML page (atomic).

    Args:
        runs: (record, run file) pairs; each record's part mesh is read beside its run file.
        path: output HTML path.
        title: the page's heading.

    Returns:
        The path written.

    Raises:
        RunRecordError: a part mesh is missing or does not match its record.
    """
    sections = []
    for n, (run, run_file) in enumerate(runs):
        ply = Path(run_file).parent / run.part_ply
        if not ply.is_file():
            raise RunRecordError(f"{run_file}: part mesh {ply} does not exist")
        mesh = trimesh.load_mesh(ply, process=False)
        sections.append(_section(run, mesh, include_js=n == 0))
    page = (
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>{''.join(sections)}</body></html>"
    )
    path = Path(path)
    atomic_write(path, page.encode())
    return path
