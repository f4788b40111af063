"""A scan sent with an ``Idempotency-Key`` is added once, however often it is sent (issue 33): the
route in both stores (Redis with a password from a file, as compose runs it), the Redis save as
one transaction, and a worker killed -9 while the client's sessions scan."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient

from vppservice.app import create_app
from vppservice.server import ServiceProcess
from vppservice.sessions import RedisStore, SessionStoreError, new_session
from vppservice.settings import ServiceSettings

PASSWORD = "redis-pw-0123456789abcdef"


@pytest.fixture(scope="module", params=["memory", "redis"])
def app_client(request, tmp_path_factory) -> Iterator[TestClient]:
    """The service in process, sessions in memory or in a password-protected redis-server."""
    extra = {}
    if request.param == "redis":
        url = request.getfixturevalue("redis_server")(password=PASSWORD)
        secret = tmp_path_factory.mktemp("secrets") / "redis_password"
        secret.write_text(PASSWORD + "\n")
        extra = {"session_store": url, "session_store_password_file": secret}
    app = create_app(ServiceSettings(cells=1, policy="heuristic", **extra))
    with TestClient(app, raise_server_exceptions=False) as client:
        assert app.state.loader.wait(120.0), app.state.loader.error
        yield client


def _scan_json(station, points: np.ndarray) -> dict:
    return {"points": points.tolist(), "joints": station.q.tolist(),
            "turntable_deg": station.turntable_deg}  # fmt: skip


def test_a_scan_sent_again_with_its_key_is_answered_alike_and_not_added(
    app_client, station, session_load
):
    scans = session_load.scans
    sid = app_client.post("/sessions").json()["session_id"]
    answers = []
    for key in ("first", "second", "second", "second"):
        answers.append(app_client.post(f"/sessions/{sid}/scans", json=_scan_json(station,
                       scans[1]), headers={"Idempotency-Key": key}))  # fmt: skip
    assert [a.status_code for a in answers] == [200] * 4
    assert [a.headers.get("Idempotent-Replayed") for a in answers] == [None, None, "true", "true"]
    assert answers[1].json() == answers[2].json() == answers[3].json()
    assert answers[1].headers["X-Request-ID"] != answers[2].headers["X-Request-ID"]
    state = app_client.get(f"/sessions/{sid}").json()
    assert state["scans_done"] == 2 and [h["scan"] for h in state["history"]] == [0, 1]


def test_a_key_with_another_request_is_a_422_and_adds_nothing(app_client, station, session_load):
    scans = session_load.scans
    sid = app_client.post("/sessions").json()["session_id"]
    url = f"/sessions/{sid}/scans"
    assert app_client.post(url, json=_scan_json(station, scans[1]),
                           headers={"Idempotency-Key": "k"}).status_code == 200  # fmt: skip
    other = app_client.post(url, json=_scan_json(station, scans[2]),
                            headers={"Idempotency-Key": "k"})  # fmt: skip
    assert other.status_code == 422 and "another request" in other.json()["detail"]
    bad = app_client.post(url, json=_scan_json(station, scans[2]),
                          headers={"Idempotency-Key": "a key\twith spaces"})  # fmt: skip
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == [
        "header",
        "Idempotency-Key",
    ]
    # without a key nothing is remembered: the same scan twice is two scans (as before keys)
    for _ in range(2):
        assert app_client.post(url, json=_scan_json(station, scans[2])).status_code == 200
    assert app_client.get(f"/sessions/{sid}").json()["scans_done"] == 3


def test_a_redis_store_needs_its_password_and_never_shows_it(redis_server):
    url = redis_server(password=PASSWORD)
    with pytest.raises(SessionStoreError) as refused:
        RedisStore(url, ttl_s=60.0).create(new_session(None, None, None))
    assert refused.value.status_code == 503
    in_url = url.replace("redis://", f"redis://:{PASSWORD}@")
    store = RedisStore(in_url, ttl_s=60.0)
    store.create(new_session(None, None, None))
    assert PASSWORD not in repr(store) and PASSWORD not in store.url


@pytest.mark.parametrize("same_key", [False, True], ids=["two-scans", "one-scan-twice"])
def test_two_saves_of_one_redis_session_never_lose_an_update(redis_server, same_key):
    # The lock's lease (0.1 s) runs out during each change (0.4 s), as when a decision outlasts
    # it: both changes run at once, and the transaction still saves each scan exactly once.
    store = RedisStore(redis_server(), ttl_s=60.0, prefix=f"lost:{same_key}:", lock_lease_s=0.1)
    session = new_session(None, None, None)
    store.create(session)
    outcomes = []

    def scan(key: str) -> None:
        def change(s) -> str:
            if s.replay(key, "fingerprint") is not None:
                return "replayed"
            time.sleep(0.4)
            s.history.append({"key": key})
            s.remember(key, "fingerprint", {"key": key})
            return "added"

        outcomes.append(store.apply(session.session_id, change))

    threads = [threading.Thread(target=scan, args=(k,)) for k in ("a", "a" if same_key else "b")]
    for t in threads:
        t.start()
        time.sleep(0.15)  # the first holds the lock, whose lease has just run out
    for t in threads:
        t.join()
    history = [h["key"] for h in store.get(session.session_id).history]
    if same_key:
        assert history == ["a"] and sorted(outcomes) == ["added", "replayed"]
    else:
        assert sorted(history) == ["a", "b"] and outcomes == ["added", "added"]


def test_a_worker_killed_during_sessions_loses_no_scan_and_adds_none_twice(
    redis_server, session_load, tmp_path
):
    env = {"VPP_SESSION_STORE": redis_server()}
    args = ["--workers", "2", "--cells", "1", "--policy", "heuristic"]
    answered: list[int] = []
    killed: list[int] = []
    t0 = time.monotonic()
    service = ServiceProcess(args, env=env, ready_timeout_s=300, log_path=tmp_path / "service.log")
    with service:
        # Both workers serve before the kill, so both hold the clients' connections.
        deadline = time.monotonic() + 120.0
        while len({httpx.get(f"{service.url}/health").json()["pid"] for _ in range(20)}) < 2:
            assert time.monotonic() < deadline, "the second worker never served"
            time.sleep(0.2)
        t_ready = time.monotonic()

        def kill_at_the_sixth_answer() -> None:
            answered.append(1)
            if len(answered) == 6:
                killed.append(service.worker_pids()[0])
                os.kill(killed[0], signal.SIGKILL)

        run = session_load.run(service.url, sessions=4, scans_each=8,
                               on_answer=kill_at_the_sixth_answer)  # fmt: skip
        t_run = time.monotonic() - t_ready
        assert killed and killed[0] not in service.worker_pids()
        session_load.check(service.url, run)
    assert len(run.sessions) == 4  # no call raised: 0 requests lost
    # The kill interrupted tries in flight; their retries were answered, each scan added once.
    assert run.failed_tries, "the kill interrupted no request: nothing was retried"
    print(f"kill -9 of a worker during 4 sessions x 8 scans: {len(run.failed_tries)} tries failed "
          f"in transit ({sorted(set(run.failed_tries))}), 0 lost, 0 added twice; both workers "
          f"serving after {t_ready - t0:.1f} s, the sessions took {t_run:.1f} s, all "
          f"{time.monotonic() - t0:.1f} s")  # fmt: skip
