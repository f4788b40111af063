"""Next-view service latency and throughput against a real uvicorn process.

A 2048-point cloud of a generated motor (one simulated scan) is sent with the robot at that scan's
configuration; ``scans_done`` cycles over the heuristic's 12 views, so the requests mix short and
long moves, and views that need the fallback search. First one client sends requests one after
the other (the baseline), then ``--concurrency`` clients send at once. Latency is end to end as
the client sees it (JSON encoding, HTTP, validation, policy, IK, collision, planning, timing).

    python bench/service_bench.py --requests 200 --concurrency 4 --workers 2

Target (issue 7): p50 <= 50 ms, p99 <= 200 ms with concurrent clients.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np

from agents.cell import Cell
from agents.env.actions import ViewRanges
from agents.nextview import DEFAULT_POLICY, HeuristicPolicy, decide
from agents.scanner import CameraModel
from vppservice.demo import SimulatedStation
from vppservice.server import ServiceProcess

_JSON = {"Content-Type": "application/json"}


def _payloads(n_points: int) -> list[bytes]:
    camera = CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    station = SimulatedStation.generated(3, camera.replace(binning=8))
    first = decide(Cell.default(), HeuristicPolicy(camera, ranges), [], station.q, 0, ranges)
    station.scan(first.q_target, first.turntable_deg)
    cloud = np.asarray(station.cloud(n_points), dtype=np.float32).tolist()
    # Encoded once: the controller's JSON encoding (~3 ms for 2048 points) is not the service's.
    return [json.dumps({"points": cloud, "joints": station.q.tolist(),
                        "turntable_deg": station.turntable_deg, "scans_done": k}).encode()
            for k in range(12)]  # fmt: skip


def _run(url: str, payloads: list[bytes], n: int, clients: int) -> tuple[list[float], list, float]:
    def one(k: int, client: httpx.Client) -> tuple[float, dict]:
        t0 = time.perf_counter()
        response = client.post("/next-view", content=payloads[k % len(payloads)], headers=_JSON)
        latency = 1e3 * (time.perf_counter() - t0)
        if response.status_code != 200:
            raise RuntimeError(f"request {k}: {response.status_code} {response.text[:200]}")
        return latency, response.json()["timings_ms"]

    sessions = [httpx.Client(base_url=url, timeout=60.0) for _ in range(clients)]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(clients) as pool:
        results = list(pool.map(lambda k: one(k, sessions[k % clients]), range(n)))
    wall = time.perf_counter() - t0
    for s in sessions:
        s.close()
    return [r[0] for r in results], [r[1] for r in results], wall


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


def _report(name: str, latencies: list[float], wall_s: float) -> float:
    rate = len(latencies) / wall_s
    print(f"{name:<28} p50 {_pct(latencies, 50):6.1f} ms  p90 {_pct(latencies, 90):6.1f} ms  "
          f"p99 {_pct(latencies, 99):6.1f} ms  max {max(latencies):6.1f} ms  "
          f"{rate:6.1f} req/s")  # fmt: skip
    return rate


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--requests", type=int, default=200)
    p.add_argument("--concurrency", type=int, nargs="+", default=[2, 4])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--cells", type=int, default=2, help="cells per worker")
    p.add_argument("--points", type=int, default=2048)
    args = p.parse_args()
    if min(args.requests, *args.concurrency, args.workers, args.cells, args.points) < 1:
        p.error("every count must be >= 1")

    payloads = _payloads(args.points)
    service_args = ["--workers", str(args.workers), "--cells", str(args.cells)]
    with ServiceProcess(service_args) as service:
        _run(service.url, payloads, 2 * len(payloads), 1)  # warm-up: every view once per worker
        seq, _, seq_wall = _run(service.url, payloads, args.requests, 1)
        runs = {c: _run(service.url, payloads, args.requests, c) for c in args.concurrency}
    print(f"{args.points}-point cloud, {args.requests} requests per row, {args.workers} workers x "
          f"{args.cells} cells, policy {DEFAULT_POLICY!r}, scans_done 0..11")  # fmt: skip
    base = _report("1 client (baseline)", seq, seq_wall)
    for clients, (latencies, timings, wall) in runs.items():
        rate = _report(f"{clients} concurrent clients", latencies, wall)
        met = _pct(latencies, 50) <= 50.0 and _pct(latencies, 99) <= 200.0
        print(f"    throughput x{rate / base:.2f} of the baseline; "
              f"target p50 <= 50 ms, p99 <= 200 ms {'met' if met else 'NOT met'}")  # fmt: skip
        medians = {s: statistics.median(t[s] for t in timings) for s in timings[0]}
        print("    server-side median per stage [ms]: "
              + ", ".join(f"{s} {v:.2f}" for s, v in medians.items()))  # fmt: skip


if __name__ == "__main__":
    main()
