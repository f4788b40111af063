"""The condition report on the live service, through the client: a session run to ``done``
answers a report of every component; bad requests get a clear 4xx."""

from __future__ import annotations

import httpx
import pytest

from agents.scanner import CameraModel
from motorgen.spec import COMPONENTS
from vppservice.client import ServiceCallError, VppClient
from vppservice.demo import SimulatedStation


def test_a_session_run_by_the_client_gets_its_condition_report(live):
    station = SimulatedStation.generated(4, CameraModel.load().replace(binning=8))
    with VppClient(live.url) as client:
        session = client.start_session(part_id="condition-test")
        for _ in range(10):
            answer = client.add_scan(session.session_id, station.newest_scan_camera,
                                     station.q.tolist(), station.turntable_deg)  # fmt: skip
            if answer.done:
                break
            station.scan(answer.joint_target, answer.turntable_deg)
        report = client.condition(session.session_id)
        client.end_session(session.session_id)
    assert report.session_id == session.session_id and report.part_id == "condition-test"
    assert report.scans_done == answer.scans_done >= 1
    assert [c.component for c in report.components] == list(COMPONENTS)
    # an intact motor: nothing is missing, broken or attached
    assert not report.tags, report.tags
    assert all(c.state in ("present", "unseen") for c in report.components)
    assert {c.component for c in report.components if c.state == "present"} >= {
        "housing", "flange", "solenoid"}  # fmt: skip
    assert 0.0 < report.reference["fit_mm"] < 5.0


def test_a_report_of_an_unknown_or_empty_session_is_a_clear_error(live):
    with VppClient(live.url) as client:
        with pytest.raises(ServiceCallError) as missing:
            client.condition("no-such-session")
        assert missing.value.status_code == 404
        session = client.start_session()
        with pytest.raises(ServiceCallError) as empty:
            client.condition(session.session_id)
        client.end_session(session.session_id)
    assert empty.value.status_code == 422 and "no scan yet" in str(empty.value.detail)
    body = httpx.get(f"{live.url}/sessions/no-such-session/condition").json()
    assert "request_id" in body
