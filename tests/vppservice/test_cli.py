"""The ``vppservice`` and ``vpp demo`` command lines: refusals exit 2, the demo runs end to end."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vppservice import cli, demo


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policy", "sac_dreams"], "--policy 'sac_dreams' must be one of"),
        (["--port", "70000"], "--port"),
        (["--workers", "0"], "--workers"),
        (["--cell-yaml", "/nonexistent.yaml"], "does not exist"),
    ],
)
def test_service_cli_refuses_bad_flags_with_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo", "--n-motors", "0"], "--n-motors"),
        (["demo", "--goal", "120"], "--goal"),
        (["demo", "--motors", "/nonexistent"], "not a directory"),
        (["scan"], "invalid choice"),
    ],
)
def test_demo_cli_refuses_bad_arguments_with_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        demo.main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_the_demo_plays_the_controller_against_the_service_and_writes_its_picture(tmp_path):
    out = tmp_path / "demo"
    run = subprocess.run(
        [sys.executable, "-m", "vppservice.demo", "demo", "--n-motors", "1", "--max-scans", "3",
         "--out", str(out)],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout + run.stderr
    table = [line for line in run.stdout.splitlines() if line.strip()[:1].isdigit()]
    assert [line.split()[0] for line in table] == ["1", "2", "3"]
    coverage = [float(line.split()[1]) for line in table]
    assert coverage == sorted(coverage) and coverage[0] > 0.0  # coverage never decreases
    assert (out / "motor_0000.png").stat().st_size > 10_000
    assert "rejected" not in run.stdout
    # the run on disk is the table printed, and its report embeds plotly.js (offline)
    from agents.report import load_run

    record = load_run(out / "motor_0000.run.json")
    assert [round(s.coverage_pct, 1) for s in record.scans] == coverage
    assert (out / "motor_0000.html").stat().st_size > 3_000_000
    # what the scans said of the part's condition: printed, kept in the run, shown in the report
    assert any(line.startswith("condition: ") for line in run.stdout.splitlines()), run.stdout
    assert len(record.condition_report["components"]) == 9
    assert "Condition from the scans" in (out / "motor_0000.html").read_text()


def test_the_demo_says_a_premature_stop_loudly_and_a_part_unlike_the_library():
    from vppservice.demo import done_line

    fine = done_line("estimate", (93.0, 91.0, 95.0), 92.5, 90.0)
    assert fine.startswith("done (estimate)") and "PREMATURE" not in fine and "library" not in fine
    assert "PREMATURE STOP" in done_line("estimate", (93.0, 91.0, 95.0), 88.0, 90.0)
    assert "PREMATURE" not in done_line("scan_cap", (80.0, 60.0, 95.0), 88.0, 90.0)
    unlike = done_line("scan_cap", (80.0, 40.0, 99.0), 93.0, 90.0, known_shape=False)
    assert "known_shape false" in unlike and "vpp-build-prior" in unlike
