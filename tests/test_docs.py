"""The README and docs/*.md stay true to the code they show.

- every command they show (code blocks and inline spans) that starts with one of the project's
  console scripts parses with that command's own argument parser: a renamed or removed flag, a
  subcommand or a choice that no longer exists fails here (flags shown in ``[...]`` as optional
  must exist);
- every Python block's imports resolve, the attributes it takes from them exist, and the keyword
  arguments it passes to them are in their signatures;
- a package doc's file table names, for each file, things that file defines;
- no doc asks a user to set PYTHONPATH (an installed project needs none).
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import importlib
import inspect
import io
import re
import shlex
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

import agents.cell.cli
import agents.evaluation.cli
import agents.evaluation.condition_fit
import agents.evaluation.estimate_calibration
import agents.evaluation.foreign_parts
import agents.learning.distill
import agents.learning.sweep
import agents.learning.train
import agents.learning.train_yaw
import agents.planning.shape_prior.build
import agents.scanner.cli
import motorgen.cli
import vppros.cli
import vppservice.cli
import vppservice.demo

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]

PARSERS: dict[str, Callable[[], argparse.ArgumentParser]] = {
    "motorgen": motorgen.cli._parser,
    "vpp-cell": agents.cell.cli._parser,
    "vpp-scan": agents.scanner.cli._parser,
    "vpp-eval": agents.evaluation.cli._parser,
    "vpp-train": agents.learning.train._parser,
    "vpp-sweep": agents.learning.sweep._parser,
    "vpp-train-yaw": agents.learning.train_yaw._parser,
    "vpp-distill": agents.learning.distill._parser,
    "vpp-build-prior": agents.planning.shape_prior.build._parser,
    "vppservice": vppservice.cli.build_parser,
    "vpp": vppservice.demo.build_parser,
    "vpp-calibrate-estimate": agents.evaluation.estimate_calibration._parser,
    "vpp-fit-condition": agents.evaluation.condition_fit._parser,
    "vpp-foreign-parts": agents.evaluation.foreign_parts._parser,
    "vpp-ros": vppros.cli.build_parser,
}

_FENCE = re.compile(r"^(?:> )?```(\w*)\s*$")
_SPAN = re.compile(r"`([^`\n]+)`")


def _blocks(text: str) -> Iterator[tuple[str, str]]:
    """(language, body) of each fenced block (also inside a "> " quote)."""
    lang, lines = None, []
    for line in text.splitlines():
        fence = _FENCE.match(line)
        if fence and lang is None:
            lang, lines = fence.group(1) or "text", []
        elif fence:
            yield lang, "\n".join(lines)
            lang = None
        elif lang is not None:
            lines.append(line[2:] if line.startswith("> ") else line)


def _command_lines(text: str) -> Iterator[str]:
    for lang, body in _blocks(text):
        if lang in ("bash", "sh", "console"):  # untyped blocks hold diagrams and output
            yield from body.replace("\\\n", " ").splitlines()
    prose = re.sub(r"^(?:> )?```.*?^(?:> )?```", "", text, flags=re.S | re.M)
    for span in _SPAN.findall(prose):
        if " " in span.strip():  # a bare `vpp-train` names the command, it does not run it
            yield span.replace("\\|", "|")


def _commands(text: str) -> Iterator[list[str]]:
    """Token lists of the project's commands shown in a doc (``.venv/bin/`` stripped)."""
    for line in _command_lines(text):
        try:
            tokens = shlex.split(line, comments=True)
        except ValueError:
            continue
        command: list[str] = []
        for token in [*tokens, "&&"]:
            if token in ("&&", "||", ";", "|"):
                if command and Path(command[0]).name in PARSERS:
                    yield [Path(command[0]).name, *command[1:]]
                command = []
            else:
                command.append(token)


def _split_optional(tokens: list[str]) -> tuple[list[str], list[str]]:
    """The tokens outside ``[...]`` and the flags inside."""
    plain, optional, depth = [], [], 0
    for token in tokens:
        depth += token.count("[")
        inner = token.strip("[]")
        if depth:
            if inner.startswith("-"):
                optional.append(inner)
        elif inner != "...":
            plain.append(token)
        depth -= token.count("]")
    return plain, optional


def _option_strings(parser: argparse.ArgumentParser, argv: list[str]) -> set[str]:
    options = {s for action in parser._actions for s in action.option_strings}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if name in argv:
                    options |= _option_strings(sub, argv)
    return options


def _shown_commands() -> list[tuple[str, list[str]]]:
    return [(doc.name, tokens) for doc in DOCS for tokens in _commands(doc.read_text())]


def test_the_parsers_cover_every_console_script():
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    assert set(scripts) == set(PARSERS)


def test_the_docs_show_commands_of_every_console_script():
    assert {tokens[0] for _, tokens in _shown_commands()} == set(PARSERS)


@pytest.mark.parametrize(
    ("doc", "tokens"), _shown_commands(), ids=lambda v: v if isinstance(v, str) else " ".join(v)
)
def test_a_command_shown_in_the_docs_parses_with_its_parser(doc, tokens):
    plain, optional = _split_optional(tokens[1:])
    parser = PARSERS[tokens[0]]()
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            parser.parse_args(plain)
        except SystemExit as exc:
            assert exc.code == 0, f"{doc}: `{' '.join(tokens)}`: {err.getvalue().strip()}"
    unknown = set(optional) - _option_strings(parser, plain)
    assert not unknown, f"{doc}: `{' '.join(tokens)}` shows options {sorted(unknown)} it lacks"


def _python_blocks() -> list[tuple[str, str]]:
    return [
        (doc.name, body)
        for doc in DOCS
        for lang, body in _blocks(doc.read_text())
        if lang == "python"
    ]


def _check_call(node: ast.Call, target: object, where: str) -> None:
    try:
        signature = inspect.signature(target)
    except (TypeError, ValueError):
        return
    params = signature.parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    for keyword in node.keywords:
        if keyword.arg is not None:
            assert keyword.arg in params, f"{where}: {target!r} takes no {keyword.arg}="


@pytest.mark.parametrize(("doc", "body"), _python_blocks(), ids=lambda v: str(v)[:40])
def test_a_python_block_uses_names_that_exist_as_shown(doc, body):
    tree = ast.parse(body)
    names: dict[str, object] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name), f"{doc}: {node.module} has no {alias.name}"
                names[alias.asname or alias.name] = getattr(module, alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                names[alias.asname or alias.name] = importlib.import_module(alias.name)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in names):  # fmt: skip
            owner = names[node.value.id]
            assert hasattr(owner, node.attr), f"{doc}: {node.value.id} has no {node.attr}"
        if isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name) and func.id in names:
                _check_call(node, names[func.id], doc)
            elif (isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name)
                  and func.value.id in names):  # fmt: skip
                _check_call(node, getattr(names[func.value.id], func.attr), doc)


def _file_tables() -> list[tuple[str, Path, list[str]]]:
    """(doc, source file, identifiers its row names) of each package doc's file table."""
    rows = []
    for doc in DOCS:
        text = doc.read_text()
        title = re.search(r"^# .*?`([a-z_.]+)`", text, flags=re.M)
        if not title:
            continue
        package = REPO / title.group(1).replace(".", "/")
        for line in text.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) < 2 or not re.fullmatch(r"(`\w+\.py`(, )?)+", cells[0]):
                continue
            files = [package / name for name in re.findall(r"`(\w+\.py)`", cells[0])]
            shown = [s for s in _SPAN.findall(cells[1]) if s.isidentifier()]
            rows += [(doc.name, f, shown) for f in files[:1]] if len(files) == 1 else []
    return rows


@pytest.mark.parametrize(("doc", "source", "shown"), _file_tables(), ids=lambda v: str(v)[-30:])
def test_a_file_table_names_what_each_file_defines(doc, source, shown):
    assert source.is_file(), f"{doc}: {source.relative_to(REPO)} does not exist"
    defined = set()
    for node in ast.walk(ast.parse(source.read_text())):
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            defined.add(node.name)
        elif isinstance(node, ast.Assign):
            defined |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    missing = set(shown) - defined
    assert not missing, f"{doc}: {source.relative_to(REPO)} does not define {sorted(missing)}"


def test_no_doc_asks_for_pythonpath():
    for doc in DOCS:
        assert "PYTHONPATH" not in doc.read_text(), doc.name
