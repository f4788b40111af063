"""uvicorn's worker supervisor, noticing a dead worker at once.

uvicorn's supervisor (``uvicorn.supervisors.Multiprocess``, 0.58) pings each worker in turn over a
pipe and waits up to ``timeout_worker_healthcheck`` for the answer. The supervisor keeps its own
copy of the worker's end of that pipe, so a worker killed while a ping is on its way never
closes the pipe: the supervisor waits the whole timeout (60 s here: ``worker_healthcheck_s``)
before it starts a replacement. That was the 63-67 s "replacement serving after" of some
``bench/robustness.py`` runs, against 6 s in the others. Closing the supervisor's copy once the
worker has started (the usual idiom for a pipe to a child process) makes the wait end with the
worker: its death reads as the end of the pipe, and the replacement starts within the
supervisor's 0.5 s loop. A hung worker is still killed after the full timeout.
"""

from __future__ import annotations

from uvicorn.supervisors import Multiprocess

__all__ = ["Supervisor"]


class Supervisor(Multiprocess):
    """``Multiprocess`` whose pings end when the pinged worker dies."""

    def keep_subprocess_alive(self) -> None:
        for process in self.processes:
            _close_workers_end(process)
        super().keep_subprocess_alive()


def _close_workers_end(process: object) -> None:
    """Close the supervisor's copy of a started worker's end of its ping pipe (a spawned worker
    holds its own copy from its start on)."""
    child_conn = getattr(process, "child_conn", None)
    if (
        child_conn is not None
        and getattr(process, "pid", None) is not None
        and not child_conn.closed
    ):
        child_conn.close()
