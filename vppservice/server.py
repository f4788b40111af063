"""A service process on a free local port: what the demo, the tests and the benchmark start.

It runs the same entry point the Docker image runs (``python -m vppservice.cli``).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import TracebackType

import httpx

__all__ = ["ServiceProcess", "ServiceStartError", "free_port"]


class ServiceStartError(RuntimeError):
    """The service process exited or did not become ready in time."""


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nothing listens on now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class ServiceProcess:
    """``python -m vppservice.cli`` as a child process, ready once ``/health`` says so.

    Use it as a context manager: the process is stopped on exit, whatever happened.

    Args:
        args: extra CLI flags (e.g. ["--workers", "2"]).
        log_path: where the process's output goes; None discards it.
        ready_timeout_s: how long to wait for ``/health`` to answer 200 [s].
        env: extra environment variables.
    """

    def __init__(
        self,
        args: list[str] | None = None,
        log_path: str | Path | None = None,
        ready_timeout_s: float = 120.0,
        env: dict[str, str] | None = None,
    ) -> None:
        self.host = "127.0.0.1"
        self.port = free_port(self.host)
        self.url = f"http://{self.host}:{self.port}"
        self.args = list(args or [])
        self.log_path = Path(log_path) if log_path else None
        self.ready_timeout_s = ready_timeout_s
        self.env = {**os.environ, **(env or {})}
        self._proc: subprocess.Popen[bytes] | None = None

    def start(self) -> ServiceProcess:
        """Start the process and wait until it is ready."""
        cmd = [sys.executable, "-m", "vppservice.cli", "--host", self.host,
               "--port", str(self.port), *self.args]  # fmt: skip
        out = self.log_path.open("wb") if self.log_path else subprocess.DEVNULL
        try:
            self._proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=self.env)
        finally:
            if self.log_path:
                out.close()
        self._wait_ready()
        return self

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + self.ready_timeout_s
        while time.monotonic() < deadline:
            if self._proc is not None and self._proc.poll() is not None:
                raise ServiceStartError(
                    f"service exited with code {self._proc.returncode} (log: {self.log_path})"
                )
            try:
                if httpx.get(f"{self.url}/health", timeout=2.0).status_code == 200:
                    return
            except httpx.TransportError:
                pass
            time.sleep(0.2)
        self.stop()
        raise ServiceStartError(f"service not ready after {self.ready_timeout_s} s")

    @property
    def pid(self) -> int | None:
        """The process id of the service (uvicorn's supervisor with several workers)."""
        return self._proc.pid if self._proc is not None else None

    def worker_pids(self) -> list[int]:
        """uvicorn's worker processes, with several workers (spawned: multiprocessing's resource
        tracker, also a child, is not one); empty with one worker (the process serves itself)."""
        if self.pid is None:
            return []
        out = subprocess.run(["pgrep", "-P", str(self.pid)], capture_output=True, text=True,
                             check=False).stdout  # fmt: skip
        pids = []
        for pid in map(int, out.split()):
            try:
                if "spawn_main" in Path(f"/proc/{pid}/cmdline").read_text():
                    pids.append(pid)
            except FileNotFoundError:  # ended since pgrep listed it (a killed worker, reaped)
                continue
        return pids

    def stop(self) -> None:
        """Terminate the process (SIGTERM, then SIGKILL after 10 s)."""
        if self._proc is None or self._proc.poll() is not None:
            return
        self._proc.terminate()
        try:
            self._proc.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(timeout=10.0)

    def __enter__(self) -> ServiceProcess:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
