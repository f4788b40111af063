"""Operations (issue 14) and honest status codes (issue 18), in process: request ids, one typed
error model, 500 for bugs, 503 only for overload, metrics, liveness, readiness, policy lock."""

from __future__ import annotations

import asyncio
import json
import re
import shutil
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
import torch
from fastapi.testclient import TestClient

from agents.evaluation.planners import make_planner
from agents.planning import POLICY_DIR
from agents.planning.shape_prior.default import default_prior_path
from agents.policies.load import LOCK_NAME, PolicyLockError, verify_policy_lock
from vppservice.app import create_app
from vppservice.errors import CellBusyError, OverloadedError
from vppservice.metrics import ServiceMetrics
from vppservice.middleware import RequestContext
from vppservice.runtime import Admission, CellPool
from vppservice.schemas import ErrorResponse
from vppservice.settings import ServiceSettings

Q_OK = [0.5, -0.9, -2.0, -1.2, 1.2, 2.0]


def _body(**overrides) -> dict:
    return {"points": [], "joints": Q_OK, "turntable_deg": 0.0} | overrides


def test_a_given_request_id_is_echoed_and_a_missing_one_is_made(client):
    given = client.post("/next-view", json=_body(joints=[9.0] * 6),
                        headers={"X-Request-ID": "cell-7.scan-3"})  # fmt: skip
    assert given.headers["X-Request-ID"] == "cell-7.scan-3"
    assert given.json()["request_id"] == "cell-7.scan-3"
    made = client.get("/health")
    assert len(made.headers["X-Request-ID"]) == 32


def test_a_request_id_that_could_forge_log_lines_is_replaced(client):
    response = client.get("/livez", headers={"X-Request-ID": 'x"\n{"event": "fake"}'})
    assert response.headers["X-Request-ID"] != 'x"\n{"event": "fake"}'
    assert len(response.headers["X-Request-ID"]) == 32


@pytest.mark.parametrize(
    ("method", "path", "kwargs", "status"),
    [
        ("post", "/next-view", {"json": _body(joints=[0.0, 0.0, 4.0, 0.0, 0.0, 0.0])}, 422),
        ("post", "/next-view", {"content": b"x" * 500_000,
                                "headers": {"Content-Type": "application/ply"}}, 413),
        ("post", "/next-view", {"content": b"x", "headers": {"Content-Type": "text/csv"}}, 415),
        ("get", "/no-such-route", {}, 404),
        ("delete", "/next-view", {}, 405),
        ("post", "/next-view", {"json": _body(joints=[0.0, 0.6, 0.0, 0.0, 0.0, 0.0])}, 409),
    ],
)  # fmt: skip
def test_every_refusal_is_the_one_typed_error_model_with_the_request_id(
    client, method, path, kwargs, status
):
    response = getattr(client, method)(path, **kwargs)
    assert response.status_code == status, response.text
    error = ErrorResponse.model_validate(response.json())
    assert error.request_id == response.headers["X-Request-ID"]


def test_a_405_names_every_method_the_path_serves(client):
    response = client.options("/sessions/0123456789abcdef0123456789abcdef")
    assert response.status_code == 405
    assert set(response.headers["Allow"].split(", ")) >= {"GET", "DELETE"}
    assert client.put("/next-view").headers["Allow"] == "POST"


def test_a_bug_answers_500_with_the_request_id_not_a_503():
    async def buggy(scope, receive, send):
        raise IndexError("a bug")

    app = RequestContext(buggy, ServiceMetrics(), decision_log=None)
    transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)

    async def call() -> httpx.Response:
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as http:
            return await http.get("/next-view", headers={"X-Request-ID": "r1"})

    response = asyncio.run(call())
    assert response.status_code == 500 and "Retry-After" not in response.headers
    assert response.json()["request_id"] == "r1" and "r1" in response.json()["detail"]


@pytest.mark.parametrize(
    ("overrides", "loc"),
    [
        ({"joints": [True, *Q_OK[1:]]}, ["body", "joints", 0]),
        ({"turntable_deg": False}, ["body", "turntable_deg"]),
        ({"points": [[True, 0.0, 0.1]] * 4}, ["body", "points", 0, 0]),
        ({"scans_done": True}, ["body", "scans_done"]),
    ],
)
def test_booleans_are_not_taken_as_numbers(client, overrides, loc):
    response = client.post("/next-view", json=_body(**overrides))
    assert response.status_code == 422, response.text
    assert response.json()["detail"][0]["loc"] == loc


def test_query_parameters_on_a_json_body_are_refused_not_ignored(client):
    response = client.post("/next-view", json=_body(), params={"frame": "base"})
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["query", "frame"]


def test_metrics_count_answers_stage_latencies_and_fallbacks(client, request_json):
    answer = client.post("/next-view", json=request_json)
    assert answer.status_code == 200
    text = client.get("/metrics").text
    assert 'vpp_answers_total{route="/next-view",status="200"}' in text
    assert 'vpp_decision_stage_seconds_count{stage="policy"}' in text
    assert 'vpp_decision_stage_seconds_count{stage="parse"}' in text
    fallback, policy = str(answer.json()["fallback_used"]).lower(), answer.json()["policy"]
    assert f'vpp_decisions_total{{fallback="{fallback}",policy="{policy}"}}' in text


def test_livez_and_health_name_the_process_version_commit_and_policy_hashes(client):
    assert client.get("/livez").json()["status"] == "alive"
    health = client.get("/health").json()
    assert health["status"] == "ready" and health["version"] == "0.2.0"
    assert len(health["commit"]) == 40 or health["commit"] == "unknown"
    lock = dict(line.split()[::-1] for line in (POLICY_DIR / LOCK_NAME).read_text().splitlines())
    assert health["policy_sha256"] == lock


def test_decisions_run_on_the_pinned_number_of_torch_threads():
    """Loading a learned policy (at its first decision: a worker starts without torch) pins
    torch's threads for the threads decisions run on, whatever the process had set before.
    Asked from a fresh thread, as a decision runs on the thread pool: a thread that set its own
    count earlier (this test's main thread) keeps it under OpenMP."""
    torch.set_num_threads(2)
    app = create_app(ServiceSettings(cells=1))
    with TestClient(app) as client, ThreadPoolExecutor(1) as pool:
        assert app.state.loader.wait(120.0), app.state.loader.error
        cloud = [[0.01 * (k % 7), 0.01 * (k % 5), 0.05 + 0.01 * (k % 3)] for k in range(64)]
        answer = client.post("/next-view", json=_body(points=cloud, policy="ppo_dense_3t1r"))
        assert answer.status_code in (200, 409), answer.text
        threads = pool.submit(torch.get_num_threads).result()
        assert threads == ServiceSettings().torch_threads == 1


def test_an_evaluation_loads_its_policy_onto_the_pinned_threads():
    torch.set_num_threads(2)
    planner = make_planner(str(POLICY_DIR / "ppo_dense_3t1r.zip"))
    assert planner.name == "ppo_dense_3t1r" and torch.get_num_threads() == 1


def test_openapi_has_examples_for_every_body_and_types_the_joints_query(client):
    schema = client.get("/openapi.json").json()
    components = schema["components"]["schemas"]
    for name in ("NextViewRequest", "NextViewResponse", "ErrorResponse", "HealthResponse",
                 "LivenessResponse", "PolicyInfo"):  # fmt: skip
        assert components[name].get("examples"), name
    params = {p["name"]: p for p in schema["paths"]["/next-view"]["post"]["parameters"]}
    assert params["joints"]["schema"] == {
        "type": "array", "items": {"type": "number"}, "minItems": 6, "maxItems": 6
    }  # fmt: skip
    assert params["joints"]["explode"] is False


def _policy_copy(tmp_path, name: str = "ppo_dense_3t1r"):
    for suffix in (".zip", ".json"):
        shutil.copy(POLICY_DIR / f"{name}{suffix}", tmp_path / f"{name}{suffix}")
    return tmp_path


def test_the_shipped_policies_match_their_lock_file():
    hashes = verify_policy_lock(POLICY_DIR)
    assert {"ppo_dense_3t1r.zip", "ppo_dense_3t3r.zip", "ppo_survey_3t1r.yaw.pt"} <= set(hashes)


def test_an_unlisted_or_changed_policy_file_is_refused_unless_allowed(tmp_path):
    folder = _policy_copy(tmp_path)
    with pytest.raises(PolicyLockError, match="there is no"):
        verify_policy_lock(folder)
    shutil.copy(POLICY_DIR / LOCK_NAME, folder / LOCK_NAME)
    assert verify_policy_lock(folder)["ppo_dense_3t1r.zip"]
    with (folder / "ppo_dense_3t1r.zip").open("ab") as f:
        f.write(b"\0")  # one byte appended: a different file
    with pytest.raises(PolicyLockError, match=r"\['ppo_dense_3t1r.zip'\]"):
        verify_policy_lock(folder)
    assert verify_policy_lock(folder, allow_unlocked=True)["ppo_dense_3t1r.zip"]


@pytest.mark.parametrize("name", ["ppo_dense_3t1r.yaw.pt", "other_prior.npz"])
def test_an_unlisted_tensor_or_array_file_is_refused_too(tmp_path, name):
    """Yaw estimators (``.pt``) and shape priors (``.npz``) unpickle no code, but
    they steer the decisions."""
    folder = _policy_copy(tmp_path)
    shutil.copy(POLICY_DIR / LOCK_NAME, folder / LOCK_NAME)
    (folder / name).write_bytes(b"data")
    with pytest.raises(PolicyLockError, match=re.escape(name)):
        verify_policy_lock(folder)


def test_a_shape_prior_rendered_for_another_scanner_is_not_served(tmp_path):
    folder = _policy_copy(tmp_path)
    prior = default_prior_path()
    record = json.loads(prior.with_suffix(".json").read_text())
    record["camera"] = "zivid2_m70"
    (folder / "shape_prior.json").write_text(json.dumps(record))
    shutil.copy(prior, folder / "shape_prior.npz")
    app = create_app(ServiceSettings(cells=1, policy_dir=folder, allow_unlocked_policies=True))
    with TestClient(app) as client:
        assert app.state.loader.wait(120.0), app.state.loader.error
        names = [p["name"] for p in client.get("/policies").json()]
    assert "ppo_dense_3t1r" in names and "shape_prior" not in names


def test_the_service_does_not_load_an_unlocked_policy_folder_and_says_why(tmp_path):
    app = create_app(ServiceSettings(cells=1, policy_dir=_policy_copy(tmp_path)))
    with TestClient(app) as client:
        health = client.get("/health")
    assert health.status_code == 503 and health.json()["status"] == "failed"
    assert "PolicyLockError" in health.json()["error"] and "Retry-After" in health.headers


def test_admission_refuses_beyond_its_limit_with_a_retry_after():
    admission = Admission(limit=2, retry_after_s=3)
    with admission.enter(), admission.enter(), pytest.raises(OverloadedError) as refused:
        admission.enter().__enter__()
    assert refused.value.retry_after_s == 3 and refused.value.status_code == 503
    with admission.enter():
        assert admission.active == 1


def test_a_cell_given_back_goes_to_the_longest_waiting_request_not_to_a_later_one():
    """First come, first served: a plain queue let a request that asked just as a cell came
    back take it before the waiter it woke (some requests then waited several decisions)."""
    pool, served = CellPool([object()], wait_s=5.0), []

    def waiter() -> None:
        with pool.hold():
            served.append("waiting since before the release")

    holding = pool.hold()
    holding.__enter__()
    thread = threading.Thread(target=waiter)
    thread.start()
    while not pool._waiting:  # the waiter is queued
        time.sleep(0.001)
    holding.__exit__(None, None, None)
    with pool.hold():  # asks right after the release, on the releasing thread
        served.append("asked after the release")
    thread.join()
    assert served == ["waiting since before the release", "asked after the release"]


def test_a_request_that_waits_in_vain_for_a_cell_is_told_to_retry_and_leaves_the_queue():
    pool = CellPool([object()], wait_s=0.05, retry_after_s=4)
    with pool.hold(), pytest.raises(CellBusyError) as busy:
        pool.hold().__enter__()
    assert busy.value.retry_after_s == 4 and not pool._waiting
    with pool.hold():  # the cell came back to the pool, not to the gone waiter
        pass


def test_a_burst_beyond_cells_and_queue_gets_503_with_retry_after(request_json):
    app = create_app(ServiceSettings(cells=1, max_queue=0, retry_after_s=2))
    with TestClient(app, raise_server_exceptions=False) as client, ThreadPoolExecutor(6) as pool:
        answers = list(pool.map(lambda _: client.post("/next-view", json=request_json), range(6)))
    codes = sorted(a.status_code for a in answers)
    assert set(codes) == {200, 503} and codes[0] == 200, codes
    refused = next(a for a in answers if a.status_code == 503)
    assert refused.headers["Retry-After"] == "2" and "retry later" in refused.json()["detail"]


def test_an_answer_given_while_requests_wait_for_a_cell_asks_the_client_to_reconnect(
    client, request_json
):
    """Keep-alive clients stay with one worker (eight of them split 7 : 1 leave a core idle):
    while more requests wait for a cell in this process than it has cells, the answer says
    Connection: close, so the next request can go to another worker; as many waiting as cells
    (the even share of 8 clients on 2 workers x 2 cells) keeps the connection."""
    runtime = client.app.state.loader.get()
    cells = runtime.cells.size
    answers = {}
    for others in (0, 2 * cells - 1, 2 * cells):  # requests already deciding or waiting
        runtime.admission.active += others
        try:
            answers[others] = client.post("/next-view", json=request_json)
        finally:
            runtime.admission.active -= others
    assert all(r.status_code == 200 for r in answers.values())
    assert "connection" not in answers[0].headers
    assert "connection" not in answers[2 * cells - 1].headers
    assert answers[2 * cells].headers["connection"] == "close"


def test_a_learned_policy_loads_at_its_first_decision_and_is_checked_again_then(
    tmp_path, request_json
):
    """A worker serves without unpickling any PPO model; the one a request names is loaded
    then, after its file is checked against the hash taken at start: a file swapped in between
    is refused with a 503 naming it, and the other policies keep serving."""
    folder = _policy_copy(_policy_copy(tmp_path), "ppo_dense_3t3r")
    shutil.copy(POLICY_DIR / LOCK_NAME, folder / LOCK_NAME)
    app = create_app(ServiceSettings(cells=1, policy_dir=folder, policy="ppo_dense_3t1r"))
    with TestClient(app) as client:
        assert app.state.loader.wait(120.0), app.state.loader.error
        policies = app.state.loader.get().policies
        learned = [p for p in policies.values() if p.kind == "learned"]
        assert learned and all(p._policy is None for p in learned)  # nothing unpickled yet
        listed = {p["name"]: p for p in client.get("/policies").json()}
        assert listed["ppo_dense_3t1r"]["n_points"] == 256  # read from its config alone
        ok = client.post("/next-view", json={**request_json, "policy": "ppo_dense_3t1r"})
        assert ok.status_code == 200, ok.text
        assert policies["ppo_dense_3t1r"]._policy is not None
        with (folder / "ppo_dense_3t3r.zip").open("ab") as f:
            f.write(b"\0")  # swapped after the start's check
        refused = client.post("/next-view", json={**request_json, "policy": "ppo_dense_3t3r"})
        again = client.post("/next-view", json={**request_json, "policy": "ppo_dense_3t1r"})
    assert refused.status_code == 503, refused.text
    assert "ppo_dense_3t3r.zip changed since its hash was checked" in refused.json()["detail"]
    assert again.status_code == 200
