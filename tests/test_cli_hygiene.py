"""Every command line (vpp-cell, vpp-scan, vpp-eval, vpp-train, vppservice, vpp) answers the same:
``--version``, defaults in ``--help``, outputs checked writable before any work, wrong file types
and bad values refused with exit 2 and a line naming the flag, one extension rule.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch
import trimesh

from agents.cell.cli import main as vpp_cell
from agents.common.cli_checks import package_version
from agents.evaluation.cli import main as vpp_eval
from agents.evaluation.condition_fit import main as vpp_fit_condition
from agents.evaluation.estimate_calibration import main as vpp_calibrate_estimate
from agents.learning.distill import main as vpp_distill
from agents.learning.sweep import main as vpp_sweep
from agents.learning.train import main as vpp_train
from agents.learning.train_yaw import main as vpp_train_yaw
from agents.planning.shape_prior.build import main as vpp_build_prior
from agents.scanner.cli import main as vpp_scan
from vppservice.cli import main as vppservice
from vppservice.demo import main as vpp

COMMANDS = {
    "vpp-cell": vpp_cell,
    "vpp-scan": vpp_scan,
    "vpp-eval": vpp_eval,
    "vpp-calibrate-estimate": vpp_calibrate_estimate,
    "vpp-fit-condition": vpp_fit_condition,
    "vpp-train": vpp_train,
    "vpp-sweep": vpp_sweep,
    "vpp-train-yaw": vpp_train_yaw,
    "vpp-distill": vpp_distill,
    "vpp-build-prior": vpp_build_prior,
    "vppservice": vppservice,
    "vpp": vpp,
}


@pytest.fixture(scope="module")
def mm_mesh(tmp_path_factory):
    path = tmp_path_factory.mktemp("mesh") / "box.stl"
    box = trimesh.creation.box(extents=(200.0, 100.0, 100.0))  # millimetres, like motorgen
    box.apply_translation((0.0, 0.0, 50.0))
    box.export(path)
    return path


@pytest.fixture
def blocked(tmp_path):
    """A path below a regular file: no one, root included, can create it."""
    (tmp_path / "a_file").write_text("x")
    return tmp_path / "a_file" / "sub"


def _refused(command, argv, capsys) -> str:
    with pytest.raises(SystemExit) as exit_info:
        COMMANDS[command](argv)
    assert exit_info.value.code == 2, (command, argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()[-1]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_answers_version(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        COMMANDS[command](["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"{command} {package_version()}"


@pytest.mark.parametrize(
    ("command", "argv", "shown"),
    [
        ("vpp-eval", ["--help"], ["default: heldout", "default: 20", "default: runs/eval"]),
        ("vpp-train", ["--help"], ["default: ppo", "default: cpu", "default: 256"]),
        ("vpp-scan", ["render", "--help"], ["default: 12", "default: 0.001"]),
        ("vpp-cell", ["render", "--help"], ["default: 0.0", "default.yaml"]),
        ("vppservice", ["--help"], ["default 8000", "default warning", "policies)"]),
    ],
)
def test_help_shows_the_defaults(command, argv, shown, capsys):
    with pytest.raises(SystemExit):
        COMMANDS[command](argv)
    text = " ".join(capsys.readouterr().out.split())
    for expected in shown:
        assert expected in text, (command, expected)


def test_an_unwritable_eval_output_is_refused_before_any_episode(blocked, capsys):
    t0 = time.perf_counter()
    line = _refused("vpp-eval", ["--agent", "setcover", "--episodes", "50", "--out", str(blocked)],
                    capsys)  # fmt: skip
    assert "--out" in line and "cannot write" in line
    assert time.perf_counter() - t0 < 10.0  # not after 50 set-cover episodes


@pytest.mark.parametrize(
    ("command", "argv"),
    [
        ("vpp-cell", ["render", "BLOCKED/cell.png"]),
        ("vpp-scan", ["render", "MESH", "BLOCKED/cov.png"]),
        ("vpp-train", ["--steps", "10", "--out", "BLOCKED"]),
        ("vpp", ["demo", "--out", "BLOCKED"]),
        ("vpp-build-prior", ["--out", "BLOCKED/prior.npz"]),
        ("vpp-fit-condition", ["fit", "--episodes", "OUT", "--out", "BLOCKED/model.json"]),
    ],
)
def test_unwritable_outputs_are_refused_with_one_line(command, argv, blocked, mm_mesh, capsys):
    argv = [a.replace("BLOCKED", str(blocked)).replace("MESH", str(mm_mesh)) for a in argv]
    assert "cannot write" in _refused(command, argv, capsys)


@pytest.fixture
def not_a_zip(tmp_path):
    path = tmp_path / "policy.zip"
    path.write_bytes(b"not a zip archive")
    return path


@pytest.fixture
def npy(tmp_path):
    path = tmp_path / "cloud.npy"
    np.save(path, np.zeros((4, 3)))
    return path


@pytest.mark.parametrize(
    ("command", "argv", "message"),
    [
        ("vpp-scan", ["best", "NPY"], "must be a STL / PLY / OBJ file"),
        ("vpp-cell", ["render", "x.png", "--config", "NPY"], "must be a YAML / YML file"),
        ("vpp-eval", ["--agent", "ZIP"], "not a zip archive"),
        ("vpp-train", ["--out", "OUT", "--init-from", "ZIP"], "not a zip archive"),
        ("vpp-scan", ["render", "MESH", "out.jpg"], "must end in .png"),
        ("vpp-cell", ["render", "out.jpg"], "must end in .png"),
        ("vpp-build-prior", ["--out", "prior.zip"], "must end in .npz"),
        ("vpp-fit-condition", ["score", "--episodes", "OUT", "--out", "s.txt"], ".json"),
    ],
)
def test_wrong_file_types_are_refused(
    command, argv, message, npy, not_a_zip, mm_mesh, tmp_path, capsys
):
    subs = {"NPY": npy, "ZIP": not_a_zip, "MESH": mm_mesh, "OUT": tmp_path / "run"}
    argv = [str(subs.get(a, a)) for a in argv]
    assert message in _refused(command, argv, capsys)


def test_one_extension_rule_upper_case_suffixes_are_accepted(mm_mesh, tmp_path):
    shouty = tmp_path / "BOX.STL"
    shouty.write_bytes(mm_mesh.read_bytes())
    out = tmp_path / "COVERAGE.PNG"
    assert vpp_scan(["render", str(shouty), str(out), "--views", "1", "--samples", "500"]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("command", "argv", "message"),
    [
        ("vpp-train", ["--out", "OUT", "--set", "batch_size=lots"], "batch_size takes a int"),
        ("vpp-train", ["--out", "OUT", "--device", "quantum"], "--device 'quantum'"),
        ("vppservice", ["--log-level", "foo"], "--log-level"),
        ("vppservice", ["--policy-dir", "/nonexistent/policies"], "/nonexistent/policies"),
        ("vpp-eval", ["--agent", "random", "--units", "furlong"], "--units"),
        ("vpp-train", ["--out", "OUT", "--survey", "120", "60", "0"], "--survey"),
        ("vpp-train-yaw", ["--motors", "OUT", "--out", "OUT", "--epochs", "0"], "--epochs"),
        ("vpp-train-yaw", ["--motors", "OUT", "--out", "OUT", "--units", "furlong"], "--units"),
        ("vpp-fit-condition", ["collect", "--conditions", "wet", "--out", "OUT"], "--conditions"),
        ("vpp-fit-condition", ["fit", "--episodes", "OUT", "--out", "m.json"], "--episodes"),
        ("vpp-eval", ["--agent", "random", "--condition-report", "--ray"], "--condition-report"),
    ],
)
def test_bad_values_are_refused_naming_the_flag(command, argv, message, tmp_path, capsys):
    argv = [str(tmp_path / "run") if a == "OUT" else a for a in argv]
    assert message in _refused(command, argv, capsys)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")
def test_a_cuda_device_without_cuda_is_refused(tmp_path, capsys):
    line = _refused("vpp-train", ["--out", str(tmp_path), "--device", "cuda"], capsys)
    assert "no CUDA device" in line


def test_a_millimetre_mesh_read_as_metres_is_refused_with_the_likely_fix(mm_mesh, capsys):
    line = _refused("vpp-scan", ["best", str(mm_mesh), "--scale", "1"], capsys)
    assert "200 m across" in line and "--scale 0.001" in line


def test_vpp_eval_runs_on_a_folder_of_parts_in_metres(tmp_path, capsys):
    import json

    parts = tmp_path / "parts"
    parts.mkdir()
    trimesh.creation.box(extents=(0.12, 0.06, 0.05)).export(parts / "bracket.stl")
    out = tmp_path / "eval"
    argv = ["--agent", "heuristic", "--motors", str(parts), "--units", "m", "--split", "all",
            "--episodes", "1", "--out", str(out)]  # fmt: skip
    assert vpp_eval(argv) == 0
    (episode,) = json.loads((out / "eval.json").read_text())["episodes"]
    assert episode["motor_id"] == "bracket" and episode["coverage"] > 30.0
    assert "wrong units" in _refused("vpp-eval", [*argv[:4], "--units", "mm", *argv[6:]], capsys)
