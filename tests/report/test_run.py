"""Run records on disk and the `vpp report` command."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from agents.report import RunRecordError, build_report, find_runs, load_run, save_run
from agents.scanner.coverage_classes import face_classes


def test_a_run_reads_back_equal_to_what_was_written(scanned_run, tmp_path):
    run = load_run(scanned_run.run_file)
    assert run.scans == tuple(scanned_run.scans)
    again = load_run(save_run(run, tmp_path / "copy.run.json"))
    assert again == run


def test_the_run_holds_the_final_face_classes_and_the_coverage_of_its_last_scan(scanned_run):
    run = load_run(scanned_run.run_file)
    expected = face_classes(scanned_run.coverage, scanned_run.coverable)
    np.testing.assert_array_equal(run.classes(), expected)
    assert run.scans[-1].surface_pct == pytest.approx(scanned_run.coverage.percent)
    assert [s.scan for s in run.scans] == [1, 2, 3]
    coverage = [s.coverage_pct for s in run.scans]
    assert coverage == sorted(coverage) and sum(s.new_pct for s in run.scans) == pytest.approx(
        coverage[-1]
    )
    # the arm's path ends where the camera took the scan
    for scan in run.scans:
        np.testing.assert_allclose(scan.camera_path_m[-1], np.array(scan.T_object_camera)[:3, 3],
                                   atol=1e-6)  # fmt: skip


def test_a_session_folder_yields_every_run_in_it(scanned_run):
    runs = find_runs(scanned_run.run_file.parent)
    assert [r.motor_id for r, _ in runs] == ["stand_in"]


@pytest.mark.parametrize(
    ("content", "message"),
    [("not json", "is not JSON"), (json.dumps({"motor_id": "m"}), "is not a run record")],
)
def test_a_bad_run_file_is_refused_naming_the_file(tmp_path, content, message):
    bad = tmp_path / "bad.run.json"
    bad.write_text(content)
    with pytest.raises(RunRecordError, match=message):
        load_run(bad)


def test_a_report_with_a_part_mesh_that_does_not_match_is_refused(scanned_run, tmp_path):
    run = load_run(scanned_run.run_file)
    short = dataclasses.replace(run, face_classes=run.face_classes[:-1])
    with pytest.raises(RunRecordError, match="face classes"):
        build_report([(short, scanned_run.run_file)], tmp_path / "r.html", "r")


def test_vpp_report_writes_one_page_with_the_plotly_script_embedded(scanned_run, tmp_path):
    out = tmp_path / "report.html"
    result = subprocess.run(
        [sys.executable, "-m", "vppservice.demo", "report", str(scanned_run.run_file), "-o",
         str(out)], capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    page = out.read_text()
    assert page.count("<table") == 1 and page.count("plotly.js v") >= 1 and len(page) > 3e6


@pytest.mark.parametrize("make", ["missing", "empty_dir", "not_a_run"])
def test_vpp_report_on_bad_input_exits_2_with_one_line(tmp_path, capsys, make):
    from vppservice.demo import main

    source = tmp_path / make
    if make == "empty_dir":
        source.mkdir()
    elif make == "not_a_run":
        source.write_text("[]")
    with pytest.raises(SystemExit) as exit_:
        main(["report", str(source), "-o", str(tmp_path / "r.html")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert "Traceback" not in err and str(source) in err.splitlines()[-1]
    assert not (tmp_path / "r.html").exists()


def test_a_condition_report_reads_back_and_is_drawn_on_the_part(scanned_run, tmp_path):
    run = load_run(scanned_run.run_file)
    centre = [0.0, 0.0, 0.05]
    report = {
        "tags": ["missing:solenoid", "attachment:cable"],
        "components": [
            {"component": "solenoid", "state": "missing", "confidence": 0.97, "looked": 0.9,
             "centre_object_m": centre},
            {"component": "ear", "state": "unseen", "confidence": 1.0, "looked": 0.0,
             "centre_object_m": centre},
            {"component": "housing", "state": "present", "confidence": 0.9, "looked": 0.8,
             "centre_object_m": centre},
        ],
        "deviations": [{"kind": "attachment", "tag": "attachment:cable", "size_mm": 40.0,
                        "centre_object_m": centre, "points": 30, "at_component": "terminals"}],
        "reference": {"name": "classic/1", "scale": 1.0, "fit_mm": 1.5, "reliable": True},
    }  # fmt: skip
    with_report = dataclasses.replace(run, condition_report=report)
    path = save_run(with_report, tmp_path / "stand_in.run.json")
    assert load_run(path).condition_report == report
    (tmp_path / run.part_ply).write_bytes((scanned_run.run_file.parent / run.part_ply).read_bytes())
    page = build_report([(with_report, path)], tmp_path / "r.html", "r").read_text()
    assert "missing:solenoid, attachment:cable" in page
    for state in ("missing", "unseen", "present"):
        assert f'<td data-field="state">{state}</td>' in page
    # one marker trace per finding kind, named so the legend tells them apart without colour
    for name in ('"name":"missing"', '"name":"unseen"', '"name":"attachment"'):
        assert name in page.replace(" ", "")
