"""Fit and score the condition report: ``vpp-fit-condition collect | fit | score``.

- ``collect`` plays the default planner with its own stop on parts of the returns suite's
  conditions (``agents.evaluation.condition_samples``) and writes one ``.npz`` per stopped
  episode (the cloud, the scans' camera poses, the manifest's tags and the truth of what was
  seen), so fitting and scoring read the same episodes again without replaying them.
- ``fit`` computes the evidence of each episode (``agents.inspection.condition``; cached in
  ``features.jsonl`` beside the episodes) and fits the condition model on training episodes.
- ``score`` reads held-out episodes and writes precision and recall per tag and condition.

    vpp-fit-condition collect --conditions damaged,mixed --parts 150 --split train --out runs/condition/train
    vpp-fit-condition fit --episodes runs/condition/train --out assets/inspection/condition_model.json
    vpp-fit-condition score --episodes runs/condition/heldout --out docs/data/condition-heldout.json
"""  # noqa: E501

from __future__ import annotations

import argparse
import functools
import io
import json
import sys
from collections.abc import Iterator, Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.common.cli_checks import HelpFormatter, add_version, check_output_file, command_args
from agents.common.process_pool import torch_safe_pool
from agents.env.conditions import CONDITIONS
from agents.evaluation.condition_metrics import tag_scores
from agents.inspection.condition_model import (
    TAG_FEATURES,
    ConditionModel,
    fit_tag,
    precision_target,
)
from motorgen.export import atomic_write

__all__ = ["episode_features", "main", "score"]

FEATURES_FILE = "features.jsonl"


def _write_episode(out: Path, episode: Any) -> Path:
    meta = {"tags": episode.tags, "seen": episode.seen, "condition": episode.condition,
            "motor_id": episode.motor_id, "placement": episode.placement,
            "coverage_pct": episode.coverage_pct}  # fmt: skip
    buffer = io.BytesIO()
    np.savez(buffer, cloud=episode.cloud, T=episode.T_object_scans, meta=json.dumps(meta))
    path = out / f"{episode.condition}-{episode.motor_id}.npz"
    atomic_write(path, buffer.getvalue())
    return path


def _episodes(folder: Path) -> list[Path]:
    return sorted(Path(folder).glob("*.npz"))


@functools.cache
def _estimator() -> Any:
    """The evidence's estimator, built once per process (the evidence needs no fitted model: it
    is what a model is fitted on)."""
    from agents.inspection import ConditionEstimator

    return ConditionEstimator.default(model=ConditionModel({}))


def _evidence_row(path: Path) -> dict[str, Any]:
    """One episode's cache row, in a pool's worker."""
    return _row(path, _estimator())


def _row(path: Path, estimator: Any) -> dict[str, Any]:
    from agents.inspection.condition import EVIDENCE_VERSION

    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        _, values = estimator.evidence(z["cloud"], list(z["T"]))
    return {"episode": path.name, "version": EVIDENCE_VERSION, "meta": meta, "values": values}


def episode_features(
    folder: Path, estimator: Any | None = None, jobs: int = 1
) -> Iterator[dict[str, Any]]:
    """Per episode of ``folder``: its ``meta`` (truth) and ``values`` (the evidence features),
    computed once and kept in the folder's ``features.jsonl`` (a line per episode, appended as
    each is done, so an interrupted run resumes); ``jobs`` processes compute them (each
    episode's evidence is independent of the others', so the rows are the same)."""
    from agents.inspection.condition import EVIDENCE_VERSION

    cache = Path(folder) / FEATURES_FILE
    done: dict[str, dict[str, Any]] = {}
    if cache.is_file():
        for line in cache.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                if row.get("version") == EVIDENCE_VERSION:  # older evidence is computed again
                    done[row["episode"]] = row
    files = _episodes(folder)
    todo = [f for f in files if f.name not in done]
    if todo:
        with cache.open("a") as fh, ExitStack() as stack:
            if jobs > 1:
                pool = stack.enter_context(torch_safe_pool(jobs))
                rows = pool.map(_evidence_row, todo, chunksize=4)
            else:
                estimator = estimator or _estimator()
                rows = (_row(f, estimator) for f in todo)
            for row in tqdm(rows, total=len(todo), desc="condition evidence", unit="episode",
                            file=sys.stderr):  # fmt: skip
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                done[row["episode"]] = row
    return (done[f.name] for f in files)


def fit(rows: Sequence[dict[str, Any]], precision: float | None = None) -> ConditionModel:
    """The condition model of training rows (every tag with >= 3 positive episodes), each tag's
    threshold at ``precision`` or its kind's target (``condition_model.PRECISION_TARGETS``)."""
    gate = ConditionModel({})
    reliable = [r for r in rows if gate.reliable(r["values"])]
    tags = {}
    for tag, features in TAG_FEATURES.items():
        # what a report could say it from: a reliable fit that looked at the tag's component
        component = gate.component_of(tag)
        mine = [
            r
            for r in reliable
            if component is None or r["values"][f"{component}.looked"] >= gate.min_looked
        ]
        labels = [tag in r["meta"]["tags"] for r in mine]
        if sum(labels) < 3:
            continue
        target = precision if precision is not None else precision_target(tag)
        tags[tag], _ = fit_tag([r["values"] for r in mine], labels, features, target)
    return ConditionModel(tags, record={"episodes": len(rows), "reliable": len(reliable),
                                        "precision_target": precision})  # fmt: skip


def score(rows: Sequence[dict[str, Any]], model: ConditionModel) -> dict[str, Any]:
    """Precision and recall per tag, over all rows and per condition, of the reports the model
    makes of the rows' evidence; and the share of each condition's rows with a reliable fit."""
    from agents.inspection.condition import decide_tags

    said = [decide_tags(r["values"], model) for r in rows]
    truth = [r["meta"]["tags"] for r in rows]

    def table(index: Sequence[int]) -> dict[str, dict[str, Any]]:
        return tag_scores([said[i] for i in index], [truth[i] for i in index])

    conditions = sorted({r["meta"]["condition"] for r in rows})
    by_condition = {c: table([i for i, r in enumerate(rows) if r["meta"]["condition"] == c])
                    for c in conditions}  # fmt: skip
    reliable = {c: round(100.0 * float(np.mean([model.reliable(r["values"]) for r in rows
                                                 if r["meta"]["condition"] == c])), 1)
                for c in conditions}  # fmt: skip
    return {"episodes": len(rows), "all": table(range(len(rows))), "by_condition": by_condition,
            "reliable_pct": reliable}  # fmt: skip


def _picture(
    folders: Sequence[Path], rows: Sequence[dict[str, Any]], model: ConditionModel, path: Path
) -> None:
    """The report of the first episode whose part misses a component, as a picture."""
    from agents.evaluation.condition_plot import plot_condition
    from agents.inspection import ConditionEstimator

    chosen = next((r for r in rows if any(t.startswith("missing:") for t in r["meta"]["tags"])),
                  rows[0])  # fmt: skip
    file = next(f / chosen["episode"] for f in folders if (f / chosen["episode"]).is_file())
    with np.load(file, allow_pickle=False) as z:
        cloud, poses = z["cloud"], list(z["T"])
    report = ConditionEstimator.default(model=model).report(cloud, poses)
    truth = ", ".join(chosen["meta"]["tags"]) or "intact"
    plot_condition(report, cloud, path, f"{chosen['episode'][:-4]} (manifest: {truth}); said")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vpp-fit-condition", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    add_version(p)
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser(
        "collect", help="play and keep stopped episodes", formatter_class=HelpFormatter
    )
    c.add_argument("--conditions", default="damaged,mixed", help="comma-separated suite conditions")
    c.add_argument("--parts", type=int, default=20, help="parts per condition")
    c.add_argument("--split", default="train", choices=["train", "heldout"])
    c.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    c.add_argument("--artefacts", default="none", choices=["none", "realistic"])
    c.add_argument("--out", type=Path, required=True, help="folder of the episodes")
    f = sub.add_parser("fit", help="fit the condition model", formatter_class=HelpFormatter)
    f.add_argument("--episodes", type=Path, action="append", required=True,
                   help="a folder of collected training episodes (repeatable)")  # fmt: skip
    f.add_argument("--precision", type=float, default=None,
                   help="one precision target for every tag (default: 0.95 for missing "
                   "components, 0.90 broken and attachments, 0.80 dents and gouges)")  # fmt: skip
    f.add_argument("--out", type=Path, required=True, help="the model's .json")
    s = sub.add_parser("score", help="score a model on episodes", formatter_class=HelpFormatter)
    s.add_argument("--episodes", type=Path, action="append", required=True,
                   help="a folder of collected held-out episodes (repeatable)")  # fmt: skip
    s.add_argument("--model", type=Path, default=None, help="default: the shipped model")
    s.add_argument("--out", type=Path, required=True, help="the scores' .json")
    for sub_parser in (f, s):
        sub_parser.add_argument("--jobs", type=int, default=1,
                                help="processes computing the episodes' evidence")  # fmt: skip
    s.add_argument(
        "--picture",
        type=Path,
        default=None,
        help="a PNG of one report (the first episode with a missing component)",
    )
    return p


def _folders(
    parser: argparse.ArgumentParser, folders: Sequence[Path], jobs: int
) -> list[dict[str, Any]]:
    if jobs < 1:
        parser.error(f"--jobs {jobs} must be >= 1")
    rows = []
    for folder in folders:
        if not _episodes(folder):
            parser.error(f"--episodes {folder}: no collected episode (.npz) there")
        rows.extend(episode_features(folder, jobs=jobs))
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command == "collect":
        from agents.evaluation.condition_samples import play_episodes

        names = args.conditions.split(",")
        bad = [n for n in names if n not in CONDITIONS]
        if bad or args.parts < 1:
            parser.error(f"--conditions {args.conditions}: each one of {sorted(CONDITIONS)}; "
                         "--parts >= 1")  # fmt: skip
        args.out.mkdir(parents=True, exist_ok=True)
        kwargs = {"artefacts": args.artefacts} if args.artefacts != "none" else {}
        played = play_episodes(names, args.parts, args.split, args.seed, env_kwargs=kwargs)
        for episode in tqdm(played, total=len(names) * args.parts, desc="episodes",
                            unit="part", file=sys.stderr):  # fmt: skip
            _write_episode(args.out, episode)
        print(f"vpp-fit-condition: {len(_episodes(args.out))} episodes in {args.out}")
        return 0
    check_output_file(parser, "--out", args.out, (".json",))
    rows = _folders(parser, args.episodes, args.jobs)
    if args.command == "fit":
        if args.precision is not None and not 0.5 <= args.precision < 1.0:
            parser.error(f"--precision {args.precision} must be in [0.5, 1)")
        model = fit(rows, args.precision)
        record = {**model.record, "command": f"vpp-fit-condition {command_args(argv)}",
                  "folders": [str(f) for f in args.episodes]}  # fmt: skip
        model = ConditionModel(model.tags, model.min_looked, record)
        model.save(args.out)
        for tag, m in model.tags.items():
            cv = m.fitted_on
            print(f"{tag:24s} positives {cv['positives']:3d}  cross-validated precision "
                  f"{cv['precision']:.2f} recall {cv['recall']:.2f}")  # fmt: skip
        return 0
    try:
        model = ConditionModel.load(args.model)
    except ValueError as exc:
        parser.error(f"--model: {exc}")
    if args.picture is not None:
        check_output_file(parser, "--picture", args.picture, (".png",))
    result = {"command": f"vpp-fit-condition {command_args(argv)}", **score(rows, model)}
    atomic_write(args.out, json.dumps(result, indent=1).encode())
    if args.picture is not None:
        _picture(args.episodes, rows, model, args.picture)
    for tag, m in result["all"].items():
        if m["parts"] or m["said"]:
            print(f"{tag:24s} parts {m['parts']:3d} said {m['said']:3d} precision "
                  f"{m['precision']} recall {m['recall']}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
