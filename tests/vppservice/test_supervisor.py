"""The worker supervisor replaces a dead worker at once, even one killed while the supervisor waits
for its ping's answer (issue 33: a replacement "serving after 63-67 s" in some bench runs), and a
worker starts without importing torch or matplotlib (the lazily loaded policies and toppra)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import httpx

from vppservice.server import ServiceProcess


def test_a_worker_killed_while_its_ping_is_unanswered_is_replaced_within_seconds(tmp_path):
    # SIGSTOP makes the worker's pong wait: the supervisor sits in its ping, up to the 60 s
    # health-check timeout; uvicorn's own supervisor, holding the worker's end of the pipe
    # itself, then waited those 60 s after the kill before it started a replacement.
    timeout_s = 60
    with ServiceProcess(["--workers", "2", "--cells", "1", "--policy", "heuristic"],
                        log_path=tmp_path / "service.log", ready_timeout_s=300.0,
                        env={"VPP_WORKER_HEALTHCHECK_S": str(timeout_s)}) as service:  # fmt: skip
        deadline = time.monotonic() + 120.0
        while len(service.worker_pids()) < 2:
            assert time.monotonic() < deadline, "two workers never ran"
            time.sleep(0.2)
        victim = service.worker_pids()[0]
        os.kill(victim, signal.SIGSTOP)
        time.sleep(2.0)  # the supervisor's loop (0.5 s) is pinging the stopped worker now
        os.kill(victim, signal.SIGKILL)
        t_kill = time.monotonic()
        while True:
            pids = service.worker_pids()
            if victim not in pids and len(pids) == 2:
                break
            assert time.monotonic() - t_kill < 20.0, "no replacement within 20 s of the kill"
            time.sleep(0.1)
        t_started = time.monotonic() - t_kill
        # the survivor and the replacement both serve
        for _ in range(4):
            assert httpx.get(f"{service.url}/health", timeout=30.0).status_code == 200
    print(f"replacement worker started {t_started:.1f} s after the kill (timeout {timeout_s} s)")
    assert t_started < timeout_s / 3


def _last_line_of(probe: str) -> str:
    """Run ``probe`` in a fresh interpreter (nothing imported yet) and return its last line."""
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=400, check=False)  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    return run.stdout.strip().splitlines()[-1]


def test_a_worker_builds_its_runtime_without_importing_torch_or_matplotlib():
    probe = (
        "import sys\n"
        "from vppservice.app import create_app\n"
        "from vppservice.runtime import Runtime\n"
        "from vppservice.settings import ServiceSettings\n"
        "runtime = Runtime(ServiceSettings(cells=1))\n"
        "assert 'shape_prior' in runtime.policies and len(runtime.policies) > 2\n"
        "print(sorted({'torch', 'stable_baselines3', 'matplotlib', 'toppra'} & set(sys.modules)))\n"
    )
    assert _last_line_of(probe) == "[]"


def test_a_loaded_worker_imports_toppra_in_the_background():
    # its first path that is not a straight line is timed by toppra: the import (0.1-0.5 s)
    # is paid after the worker serves, not by that request
    probe = (
        "import sys, time\n"
        "from vppservice.runtime import RuntimeLoader\n"
        "from vppservice.settings import ServiceSettings\n"
        "loader = RuntimeLoader(ServiceSettings(cells=1))\n"
        "loader.start()\n"
        "assert loader.wait(300), loader.error\n"
        "deadline = time.monotonic() + 60\n"
        "while 'toppra.algorithm' not in sys.modules and time.monotonic() < deadline:\n"
        "    time.sleep(0.05)\n"
        "print('toppra.algorithm' in sys.modules)\n"
    )
    assert _last_line_of(probe) == "True"
