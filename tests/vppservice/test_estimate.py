"""The coverage estimate and ``done`` on the live service, through the client: in a session's
answers and history, and in a stateless answer."""

from __future__ import annotations

from agents.scanner import CameraModel
from vppservice.client import VppClient
from vppservice.demo import SimulatedStation


def _inspect(client: VppClient, station: SimulatedStation, **session) -> tuple[list, list]:
    """A session run to its ``done`` (at most 10 scans): (answer, true coverage) per scan, and
    the session's history."""
    started = client.start_session(**session)
    answers = []
    for _ in range(10):
        answer = client.add_scan(started.session_id, station.newest_scan_camera,
                                 station.q.tolist(), station.turntable_deg)  # fmt: skip
        answers.append((answer, station.psi))
        if answer.done:
            break
        station.scan(answer.joint_target, answer.turntable_deg)
    history = client.session(started.session_id).history
    client.end_session(started.session_id)
    return answers, history


def test_a_session_reports_its_estimate_each_scan_and_says_done_at_the_goal(live):
    station = SimulatedStation.generated(4, CameraModel.load().replace(binning=8))
    with VppClient(live.url) as client:
        answers, history = _inspect(client, station, part_id="estimate-test")
    first, _ = answers[0]
    assert first.coverage_estimate.value_pct == 0.0 and not first.done  # no scan yet
    last, true_pct = answers[-1]
    assert last.done and last.done_reason in ("estimate", "scan_cap")
    if last.done_reason == "estimate":
        assert true_pct >= 90.0, "a premature stop"
    # a valid next view still comes with done
    assert len(last.joint_target) == 6 and last.trajectory.points
    # the estimate follows the truth and rises with the scans
    values = [a.coverage_estimate.value_pct for a, _ in answers]
    assert values == sorted(values)
    for answer, truth in answers[1:]:
        e = answer.coverage_estimate
        assert e.low_pct <= e.value_pct <= e.high_pct and abs(e.value_pct - truth) < 6.0
        # the session's scans are the prior's candidates: what their views should show is known,
        # and a motor of the family leaves little of it unexplained
        assert e.evidence == "views" and 0.0 <= e.unexplained_pct < 50.0 and e.known_shape
    # the session keeps the estimate per scan
    assert [h.coverage_estimate.value_pct for h in history] == values
    assert history[-1].done == last.done


def test_a_stateless_answer_carries_the_estimate_of_the_cloud_it_was_sent(live):
    station = SimulatedStation.generated(4, CameraModel.load().replace(binning=8))
    with VppClient(live.url) as client:
        empty = client.next_view(None, station.q.tolist(), station.turntable_deg)
        station.scan(empty.joint_target, empty.turntable_deg)
        after = client.next_view(station.cloud(2048), station.q.tolist(), station.turntable_deg,
                                 frame="object", scans_done=1)  # fmt: skip
    assert empty.coverage_estimate.scans == 0 and not empty.done
    assert after.coverage_estimate.scans == 1 and 10.0 < after.coverage_estimate.value_pct < 70.0
    assert after.done_reason is None


def test_a_session_a_ppo_policy_decides_gets_its_off_grid_scans_ray_cast(live):
    """The policy's continuous views are off the prior's candidates: what each scan showed of
    the hypotheses is ray cast (``rays`` evidence), so the estimate follows the truth and its
    stop can fire (with the cloud alone it never did)."""
    station = SimulatedStation.generated(4, CameraModel.load().replace(binning=8))
    with VppClient(live.url) as client:
        answers, _ = _inspect(client, station, policy="ppo_dense_3t1r", part_id="ppo-estimate")
    assert answers[0][0].policy == "ppo_dense_3t1r"
    for answer, truth in answers[1:]:
        e = answer.coverage_estimate
        assert e.evidence == "rays" and e.unexplained_pct is not None and e.known_shape
        assert abs(e.value_pct - truth) < 6.0 and e.low_pct <= truth + 2.0
    last, true_pct = answers[-1]
    if last.done_reason == "estimate":
        assert true_pct >= 90.0, "a premature stop"
