"""Robustness of the next-view service: bad inputs, crash-class clouds under load, a killed worker.

Against a real service (``python -m vppservice.cli --workers 2``, 2 cells per worker, bodies up to
16 MiB: ``VPP_MAX_BODY_BYTES``, the limit before full scanner frames were accepted):

1. start-up: time until both workers serve, RSS per worker, no worker killed while loading;
2. the bad-input catalogue (issue 18's findings and more): each must get its 4xx;
3. schemathesis with every check against ``/openapi.json``;
4. load: ``--clients`` clients send 2048-point clouds for ``--seconds`` while one more client
   injects the crash-class clouds of issue 18 (flat, tilted, at any angle) every 0.5 s; the load
   clients must see no error. They are ``vppservice.client.VppClient``s (binary PLY, its retries),
   so the latencies and the errors are what a user of the client sees;
5. ``/health`` latency while 1 MiB JSON bodies (the JSON limit), 16 MiB PLY bodies and
   100,000-point PLY clouds (the point limit) arrive;
6. kill -9 of one worker under load: tries that failed in transit (the client retries them),
   requests lost (failed after the retries), time until a replacement serves;
7. worker RSS before and after.

One table is printed. The exit code is 1 if any gate fails, each named on a ``FAIL:`` line: a
bad input answered a wrong status, a 5xx (other than the kill's), schemathesis' exit code, a
worker killed while loading, a request lost to the kill, a replacement that never serves.
``--short`` runs each part briefly (the CI test).

    nice -n 10 python bench/robustness.py             # 8 clients x 60 s
    python bench/robustness.py --short
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import httpx
import numpy as np

from agents.baselines import HeuristicPlanner
from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.planning import decide
from agents.scanner import CameraModel
from vppservice.client import ServiceCallError, VppClient
from vppservice.demo import SimulatedStation
from vppservice.ply import write_ply_points
from vppservice.server import ServiceProcess

_JSON = {"Content-Type": "application/json"}
_PLY = {"Content-Type": "application/octet-stream"}
Q = [0.5445, -0.8604, -2.0141, -1.2357, 1.1921, 2.0124]


class LoadRequest(NamedTuple):
    """One request of the load (``VppClient.next_view``'s arguments)."""

    points: np.ndarray
    joints: list[float]
    turntable_deg: float
    scans_done: int


def _payloads(n_points: int) -> list[LoadRequest]:
    """12 requests of the load: motor seed 3 after one heuristic scan, ``n_points`` points."""
    camera = CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    station = SimulatedStation.generated(3, camera.replace(binning=8))
    first = decide(Cell.default(), HeuristicPlanner.served(camera), [], station.q, 0, ranges)
    station.scan(first.q_target, first.turntable_deg)
    cloud = np.asarray(station.cloud(n_points), dtype=np.float32)
    return [LoadRequest(cloud, station.q.tolist(), station.turntable_deg, k) for k in range(12)]


class Probe(NamedTuple):
    """One hand-made request and the statuses it may get."""

    name: str
    send: Callable[[httpx.Client], httpx.Response]
    allowed: tuple[int, ...]


def _json(body: object, **params: object) -> Callable[[httpx.Client], httpx.Response]:
    raw = body if isinstance(body, bytes) else json.dumps(body).encode()
    return lambda c: c.post("/next-view", content=raw, headers=_JSON, params=params)


def _ply(data: bytes, **params: object) -> Callable[[httpx.Client], httpx.Response]:
    query = {"joints": ",".join(map(str, Q)), "turntable_deg": 0, **params}
    return lambda c: c.post("/next-view", content=data, headers=_PLY, params=query)


def _planes() -> dict[str, np.ndarray]:
    """Crash-class clouds: flat at an angle, collinear, one point, tiny; float32 as sent."""
    rng = np.random.default_rng(2)
    uv = rng.uniform(-0.1, 0.1, (20, 2))
    clouds = {"plane y=0.577x": np.c_[uv[:, 0], 0.577 * uv[:, 0], 0.1 + uv[:, 1]],
              "plane x=y, 1e-9 noise": np.c_[uv[:, 0], uv[:, 0] + 1e-9 * rng.standard_normal(20),
                                             0.1 + uv[:, 1]]}  # fmt: skip
    for k in range(4):
        normal = rng.standard_normal(3)
        basis = np.linalg.svd(normal[None, :])[2][1:]
        clouds[f"plane at random angle {k}"] = 0.1 * rng.uniform(-1, 1, (40, 2)) @ basis + [
            0,
            0,
            0.1,
        ]
    t = rng.uniform(-0.1, 0.1, (20, 1))
    clouds["line at an angle"] = t * [0.3, 0.5, 0.8] + [0, 0, 0.1]
    clouds["one point repeated"] = np.tile([0.01, 0.02, 0.1], (12, 1))
    clouds["tiny blob 1e-7 m"] = 1e-7 * rng.standard_normal((20, 3)) + [0, 0, 0.1]
    return {k: v.astype(np.float32) for k, v in clouds.items()}


def _header_ply(header: str, body: bytes) -> bytes:
    return f"ply\nformat binary_little_endian 1.0\n{header}end_header\n".encode() + body


def _catalogue() -> list[Probe]:
    ok = {"joints": Q, "turntable_deg": 0.0}
    xyz = "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
    big_json = b'{"points": [' + b"[0.1, 0.1, 0.1], " * (16 * 1024 * 1024 // 17) + b"[0,0,0]]}"
    four = [[0.0, 0.0, 0.1]] * 4
    bad = [
        ("PLY bare 'property' line", _ply(_header_ply("element vertex 1\nproperty\n", b""))),
        ("PLY property declared twice", _ply(_header_ply(xyz + "property float x\n", b"\0" * 40))),
        ("PLY count 10 over a 2048-point body",
         _ply(write_ply_points(np.zeros((2048, 3))).replace(b"vertex 2048", b"vertex 10", 1))),
        ("PLY truncated body", _ply(write_ply_points(np.zeros((20, 3)))[:-7])),
        ("PLY list property", _ply(_header_ply("element vertex 1\nproperty list uchar int x\n",
                                               b""))),
        ("PLY non-ASCII header", _ply(b"ply\nformat \xff\nend_header\n")),
        ("PLY no end_header", _ply(b"ply\nformat ascii 1.0\nelement vertex 1\n")),
        ("PLY 10^20 vertices declared", _ply(_header_ply(xyz.replace(" 2\n", " " + "9" * 20 + "\n"),
                                                         b""))),
        ("PLY NaN points", _ply(write_ply_points(np.full((5, 3), np.nan)))),
        ("PLY in millimetres", _ply(write_ply_points(np.full((5, 3), 150.0)))),
        ("PLY 5 joints", _ply(write_ply_points(np.zeros((5, 3))), joints="1,2,3,4,5")),
        ("PLY unknown query parameter", _ply(write_ply_points(np.zeros((5, 3))), speed=3)),
        ("JSON joints as booleans", _json({**ok, "joints": [True, *Q[1:]]})),
        ("JSON turntable as boolean", _json({**ok, "turntable_deg": True})),
        ("JSON point coordinate as boolean", _json({**ok, "points": [[True, 0, 0.1]] * 4})),
        ("JSON scans_done as boolean", _json({**ok, "scans_done": True})),
        ("JSON with a query parameter", _json({**ok, "points": four}, frame="base")),
        ("JSON NaN coordinate", _json(b'{"points": [[NaN, 0, 0]], "joints": %s, '
                                      b'"turntable_deg": 0}' % json.dumps(Q).encode())),
        ("JSON Infinity table angle", _json(b'{"points": [], "joints": %s, "turntable_deg": '
                                            b'Infinity}' % json.dumps(Q).encode())),
        ("JSON 2-vector point", _json({**ok, "points": [[0, 0]]})),
        ("JSON points not a list", _json({**ok, "points": 3})),
        ("JSON 3 joints", _json({**ok, "joints": [0, 0, 0]})),
        ("JSON joint outside its limit", _json({**ok, "joints": [0, 0, 4.0, 0, 0, 0]})),
        ("JSON unknown field", _json({**ok, "colour": 1})),
        ("JSON unknown policy", _json({**ok, "policy": "sac_dreams"})),
        ("JSON frame 'world'", _json({**ok, "frame": "world"})),
        ("JSON truncated", _json(b'{"points": [')),
        ("JSON not an object", _json(b"[1, 2, 3]")),
        ("JSON deeply nested", _json(b"[" * 100_000 + b"]" * 100_000)),
        ("JSON 16 MiB body", _json(big_json)),
        ("media text/csv", lambda c: c.post("/next-view", content=b"x",
                                            headers={"Content-Type": "text/csv"})),
        ("PLY 17 MiB body", _ply(b"\0" * (17 * 1024 * 1024))),
        ("X-Request-ID with a newline", lambda c: c.get("/health",
                                                        headers={"X-Request-ID": "a\tb"})),
    ]  # fmt: skip
    probes = [Probe(name, send, tuple(range(400, 500))) for name, send in bad]
    probes[-1] = probes[-1]._replace(allowed=(200,))
    for name, cloud in _planes().items():
        probes.append(Probe(f"JSON {name}", _json({**ok, "points": cloud.tolist()}), (200, 409)))
        probes.append(Probe(f"PLY {name}", _ply(write_ply_points(cloud)), (200, 409)))
    return probes


def _rss_mb(pid: int) -> float:
    text = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+)", text).group(1)) / 1024


class LoadResult(NamedTuple):
    """The load's answered calls' latencies, its lost calls, and its tries that failed."""

    latencies_ms: list[float]
    errors: int  # calls that failed after the client's retries: lost to the user
    error_samples: list[str]
    failed_tries: int  # tries that failed in transit or with a 5xx (the client retried them)


class _CountingTransport(httpx.HTTPTransport):
    """httpx's transport, counting the tries that failed (in transit, or with a 5xx)."""

    def __init__(self) -> None:
        super().__init__()
        self.failed = 0

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        try:
            response = super().handle_request(request)
        except httpx.TransportError:
            self.failed += 1
            raise
        self.failed += response.status_code >= 500
        return response


def _load(url: str, payloads: list[LoadRequest], clients: int, seconds: float) -> LoadResult:
    stop = time.monotonic() + seconds
    latencies: list[float] = []
    errors: list[str] = []
    lock = threading.Lock()
    transports = [_CountingTransport() for _ in range(clients)]

    def client(i: int) -> None:
        with VppClient(url, timeout_s=60.0, transport=transports[i]) as vpp:
            k = i
            while time.monotonic() < stop:
                request = payloads[k % len(payloads)]
                t0 = time.perf_counter()
                try:
                    vpp.next_view(request.points, request.joints, request.turntable_deg,
                                  scans_done=request.scans_done)  # fmt: skip
                    failure = None
                except ServiceCallError as exc:
                    failure = str(exc)[:160]
                with lock:
                    if failure:
                        errors.append(failure)
                    else:
                        latencies.append(1e3 * (time.perf_counter() - t0))
                k += clients

    with ThreadPoolExecutor(clients) as pool:
        list(pool.map(client, range(clients)))
    return LoadResult(latencies, len(errors), errors[:5], sum(t.failed for t in transports))


def _inject(url: str, seconds: float, every_s: float) -> tuple[int, int]:
    """Crash-class clouds sent while the load runs: (sent, answered other than 200/409)."""
    clouds = list(_planes().values())
    stop = time.monotonic() + seconds
    sent = bad = 0
    with httpx.Client(base_url=url, timeout=60.0) as http:
        while time.monotonic() < stop:
            cloud = clouds[sent % len(clouds)]
            r = http.post("/next-view", json={"points": cloud.tolist(), "joints": Q,
                                              "turntable_deg": 0.0})  # fmt: skip
            sent, bad = sent + 1, bad + (r.status_code not in (200, 409))
            time.sleep(every_s)
    return sent, bad


def _health_while(url: str, send: Callable[[httpx.Client], httpx.Response], n: int) -> float:
    """Worst /health latency [ms] while ``n`` requests of ``send`` run, 2 at a time."""
    done = threading.Event()
    worst = 0.0

    def watch() -> None:
        nonlocal worst
        with httpx.Client(base_url=url, timeout=30.0) as http:
            while not done.is_set():
                t0 = time.perf_counter()
                http.get("/health")
                worst = max(worst, 1e3 * (time.perf_counter() - t0))
                time.sleep(0.01)

    watcher = threading.Thread(target=watch)
    watcher.start()
    with ThreadPoolExecutor(2) as pool, httpx.Client(base_url=url, timeout=60.0) as http:
        list(pool.map(lambda _: send(http), range(n)))
    done.set()
    watcher.join()
    return worst


def _kill_one_worker(service: ServiceProcess, payloads: list[LoadRequest], clients: int,
                     seconds: float) -> tuple[LoadResult, float]:  # fmt: skip
    """kill -9 a worker 2 s into a load run: the load's result and the recovery time [s]."""
    before = service.worker_pids()
    recovery: list[float] = []

    def kill_and_watch() -> None:
        time.sleep(2.0)
        os.kill(before[0], signal.SIGKILL)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 300:
            now = set(service.worker_pids()) - set(before)
            if now and _serving(service.url, now):
                recovery.append(time.monotonic() - t0)
                return
            time.sleep(0.2)

    killer = threading.Thread(target=kill_and_watch)
    killer.start()
    result = _load(service.url, payloads, clients, seconds)
    killer.join()
    return result, recovery[0] if recovery else float("nan")


def _serving(url: str, pids: set[int]) -> bool:
    with httpx.Client(base_url=url, timeout=5.0) as http:
        return any(http.get("/health").json().get("pid") in pids for _ in range(20))


def _schemathesis(url: str, examples: int) -> tuple[int, str]:
    run = subprocess.run(
        [str(Path(sys.executable).with_name("schemathesis")),
         "--config-file", str(Path(__file__).with_name("schemathesis.toml")),
         "run", f"{url}/openapi.json", "--checks", "all", "--max-examples", str(examples),
         "--no-color"],
        capture_output=True, text=True, timeout=1800, check=False,
        cwd=tempfile.gettempdir(),  # its .schemathesis/ cache stays out of the repository
    )  # fmt: skip
    return run.returncode, run.stdout[-1500:]


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def _in_process_ms(payloads: list[LoadRequest]) -> float:
    """Median time of the load's decisions in this process, one torch thread [ms]: the
    machine's speed in this run (this VM's drifts 2-3x within an hour), beside the latencies."""
    import torch

    from vppservice.runtime import Runtime
    from vppservice.settings import ServiceSettings

    torch.set_num_threads(1)
    runtime = Runtime(ServiceSettings())
    times = []
    for r in payloads * 3:
        t0 = time.perf_counter()
        runtime.decide(np.asarray(r.points, dtype=np.float64), "object", np.asarray(r.joints),
                       r.turntable_deg, r.scans_done, None, None)  # fmt: skip
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times[len(payloads) :])  # the first round warms up


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--clients", type=int, default=8)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--examples", type=int, default=50, help="schemathesis examples per operation")
    p.add_argument("--short", action="store_true", help="10 s load, 10 examples (the CI test)")
    args = p.parse_args()
    if args.short:
        args.seconds, args.examples = 10.0, 10
    payloads = _payloads(2048)
    decide_ms = _in_process_ms(payloads)
    log = Path(tempfile.mkdtemp()) / "service.log"
    t0 = time.monotonic()
    # The 16 MiB body limit of a deployment without full scanner frames (docs/service.md,
    # "Bounded memory"): the 16 MiB PLY bodies below are refused as before the frames came.
    env = {"VPP_MAX_BODY_BYTES": str(16 * 1024 * 1024)}
    with ServiceProcess(["--workers", "2", "--log-level", "info"], log_path=log,
                        ready_timeout_s=900.0, env=env) as service:  # fmt: skip
        while log.read_text().count("Application startup complete") < 2:
            time.sleep(0.2)
        start_s = time.monotonic() - t0
        pids = service.worker_pids()
        rss_start = [_rss_mb(p) for p in pids]
        killed_at_start = log.read_text().count("died")

        with httpx.Client(base_url=service.url, timeout=60.0) as http:
            outcomes = [(probe, probe.send(http).status_code) for probe in _catalogue()]
        wrong = [(probe.name, code) for probe, code in outcomes if code not in probe.allowed]
        five = sum(code >= 500 for _, code in outcomes)
        rss_after_bad = [_rss_mb(p) for p in pids]

        st_rc, st_out = _schemathesis(service.url, args.examples)

        with ThreadPoolExecutor(1) as pool:
            injected = pool.submit(_inject, service.url, args.seconds, 0.5)
            load = _load(service.url, payloads, args.clients, args.seconds)
            sent, bad_inject = injected.result()
        rss_after_load = [_rss_mb(p) for p in service.worker_pids()]

        one_mib = b'{"points": [' + b"[0.1, 0.1, 0.1], " * (1024 * 1024 // 17 - 20) + b"[0,0,0]]"
        one_mib += b', "joints": %s, "turntable_deg": 0}' % json.dumps(Q).encode()
        rng = np.random.default_rng(0)
        big_ply = write_ply_points(rng.uniform(-0.1, 0.1, (1_398_000, 3)))  # 16 MiB
        max_ply = write_ply_points(rng.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.2], (100_000, 3)))
        health_json = _health_while(service.url, _json(one_mib), 8)
        health_ply = _health_while(service.url, _ply(big_ply), 8)
        health_max = _health_while(service.url, _ply(max_ply, scans_done=1), 8)
        t_big = time.perf_counter()
        with httpx.Client(base_url=service.url, timeout=60.0) as http:
            big_status = _json(b"[" + b"0.1, " * (16 * 1024 * 1024 // 5) + b"0]")(http).status_code
        big_s = time.perf_counter() - t_big

        kill_load, recovery_s = _kill_one_worker(service, payloads, args.clients,
                                                 max(10.0, args.seconds / 3))  # fmt: skip
        rss_end = [_rss_mb(p) for p in service.worker_pids()]

    rows = [
        ("in-process decision of the load's requests, median [ms]", f"{decide_ms:.1f}"),
        ("start-up: both workers serving [s]", f"{start_s:.1f}"),
        ("start-up: workers killed while loading", str(killed_at_start)),
        ("RSS per worker after start [MB]", " / ".join(f"{r:.0f}" for r in rss_start)),
        ("bad inputs tried / wrong status", f"{len(outcomes)} / {len(wrong)} {wrong or ''}"),
        ("bad inputs answered 5xx", str(five)),
        ("RSS growth after the bad inputs [MB]",
         " / ".join(f"{b - a:+.0f}" for a, b in zip(rss_start, rss_after_bad, strict=True))),
        ("schemathesis --checks all (exit code)", str(st_rc)),
        (f"load held: {args.clients} clients x {args.seconds:.0f} s, 2048 points",
         f"{len(load.latencies_ms)} answers, {load.errors} errors {load.error_samples or ''}"),
        ("load latency p50 / p99 [ms]",
         f"{statistics.median(load.latencies_ms):.0f} / {_percentile(load.latencies_ms, 99):.0f}"),
        ("crash-class clouds injected during the load / not 200 or 409", f"{sent} / {bad_inject}"),
        ("RSS per worker after the load [MB]", " / ".join(f"{r:.0f}" for r in rss_after_load)),
        ("worst /health latency during 1 MiB JSON bodies [ms]", f"{health_json:.0f}"),
        ("worst /health latency during 16 MiB PLY bodies (refused) [ms]", f"{health_ply:.0f}"),
        ("worst /health latency during 100,000-point PLY decisions [ms]", f"{health_max:.0f}"),
        ("16 MiB JSON body: status, answered in [s]", f"{big_status}, {big_s:.2f}"),
        ("kill -9 of a worker under load: tries failed in transit (retried by the client)",
         str(kill_load.failed_tries)),
        ("kill -9 of a worker under load: requests lost", f"{kill_load.errors} of "
         f"{kill_load.errors + len(kill_load.latencies_ms)} {kill_load.error_samples[:2] or ''}"),
        ("kill -9: replacement worker serving after [s]", f"{recovery_s:.1f}"),
        ("RSS per worker at the end [MB]", " / ".join(f"{r:.0f}" for r in rss_end)),
        ("5xx other than the injected kill", str(five + bad_inject + load.errors)),
    ]  # fmt: skip
    width = max(len(name) for name, _ in rows)
    print(f"robustness, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    print(f"5xx other than the injected kill: {five + bad_inject + load.errors}")
    if st_rc != 0:
        print(st_out)
    failures = _gates(wrong, five + bad_inject + load.errors, st_rc, killed_at_start,
                      kill_load.errors, recovery_s)  # fmt: skip
    for failure in failures:
        print(f"FAIL: {failure}")
    return 1 if failures else 0


def _gates(wrong: list, errors: int, schemathesis_rc: int, killed_at_start: int, lost: int,
           recovery_s: float) -> list[str]:  # fmt: skip
    """What failed, one line each (none: the run passes). The gate enforces what the table
    reports: a run that lost requests or never got its worker back is not a pass."""
    checks = [
        (bool(wrong), f"{len(wrong)} bad inputs answered a wrong status"),
        (errors > 0, f"{errors} answers 5xx or errors other than the injected kill"),
        (schemathesis_rc != 0, f"schemathesis exited {schemathesis_rc}"),
        (killed_at_start > 0, f"{killed_at_start} workers killed while loading"),
        (lost > 0, f"{lost} requests lost to the kill (failed after the client's retries)"),
        (math.isnan(recovery_s), "the replacement worker never served"),
    ]
    return [message for failed, message in checks if failed]


if __name__ == "__main__":
    sys.exit(main())
