"""``vppservice``: run the next-view service with uvicorn.

Flags override ``VPP_*`` environment variables; with ``--workers K`` each worker process builds
its own policies and cell pool from the same settings (passed on through the environment). A
worker accepts requests once it has loaded; uvicorn's supervisor waits ``worker_healthcheck_s``
for its pings meanwhile, and on SIGTERM in-flight requests get ``graceful_shutdown_s`` to finish.

Binding anything but loopback without an API token (``VPP_API_TOKEN``, ``VPP_API_TOKEN_FILE``) is
refused (exit 2) unless ``--insecure`` says so: the service would answer anyone on the network.
Tokens come from the environment or a file only, never a flag (a flag shows in ``ps``).
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import uvicorn
from pydantic import SecretStr, ValidationError

from agents.common.cli_checks import LOG_LEVELS, add_version
from vppservice.supervisor import Supervisor

if TYPE_CHECKING:
    from vppservice.settings import ServiceSettings

__all__ = ["build_parser", "main"]

_FLAGS = ("host", "port", "workers", "policy", "policy_dir", "cells", "cell_yaml", "seed",
          "torch_threads", "allow_unlocked_policies", "log_level", "insecure")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    # Imported here, not at the top: each uvicorn worker re-imports this module before it answers
    # its supervisor's pings, and the settings import the decision core (torch).
    from vppservice.settings import ServiceSettings

    try:
        defaults = ServiceSettings()
    except ValidationError:  # a bad VPP_* value: refused by _settings, with its one line
        defaults = ServiceSettings.model_construct()
    p = argparse.ArgumentParser(prog="vppservice", description=__doc__.splitlines()[0])
    add_version(p)
    p.add_argument("--host", help=f"interface to bind (default {defaults.host}: loopback only)")
    p.add_argument("--port", type=int, help=f"TCP port (default {defaults.port})")
    p.add_argument("--workers", type=int, help=f"worker processes (default {defaults.workers})")
    p.add_argument("--policy", help=f"default decision policy (default {defaults.policy})")
    p.add_argument(
        "--policy-dir", help=f"folder of planner files: .zip policies, .npz shape priors (default "
        f"{defaults.policy_dir})"
    )
    p.add_argument("--cells", type=int, help=f"cells per worker (default {defaults.cells})")
    p.add_argument("--cell-yaml", help="another cell layout YAML")
    p.add_argument("--seed", type=int, help="seed of the observation sampling and fallback search")
    p.add_argument(
        "--torch-threads",
        type=int,
        help=f"torch threads per worker (default {defaults.torch_threads})",
    )
    p.add_argument("--allow-unlocked-policies", action="store_true", default=None,
                   help="load policy files policies.lock does not list or whose hash changed "
                   "(they are pickles: only for files you trust)")  # fmt: skip
    p.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        help=f"uvicorn log level (default {defaults.log_level}; VPP_LOG_LEVEL too)",
    )
    p.add_argument("--insecure", action="store_true", default=None,
                   help="serve a non-loopback --host without an API token (VPP_API_TOKEN or "
                   "VPP_API_TOKEN_FILE): anyone who reaches the port may call it")  # fmt: skip
    return p


def _is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine's loopback only (a name other than localhost, or a
    wildcard such as 0.0.0.0 or ::, may reach other machines)."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _settings(args: argparse.Namespace, parser: argparse.ArgumentParser) -> ServiceSettings:
    from vppservice.settings import ServiceSettings

    given = {k: getattr(args, k) for k in _FLAGS if getattr(args, k) is not None}
    try:
        settings = ServiceSettings(**given)
    except ValidationError as exc:
        first = exc.errors()[0]
        # A setting checked across fields (the token and password files) has no location.
        where = f"--{str(first['loc'][0]).replace('_', '-')}: " if first["loc"] else ""
        parser.error(where + first["msg"].removeprefix("Value error, "))
    if not settings.api_tokens and not settings.insecure and not _is_loopback(settings.host):
        # One line, no usage: it is what `docker logs` shows of a container that will not start.
        parser.exit(2, f"{parser.prog}: error: --host {settings.host} is not loopback and no API "
                    "token is set: set VPP_API_TOKEN or VPP_API_TOKEN_FILE, or pass --insecure\n")
    # A --policy-dir or --policy typed at the terminal is refused at once; a default policy or
    # folder named by VPP_POLICY / VPP_POLICY_DIR (a deployment) that is missing lets the service
    # start degraded: /health says why (503) and the other policies answer, instead of a
    # container that exits and restarts in a loop.
    if args.policy_dir is not None and not settings.policy_dir.is_dir():
        parser.error(f"--policy-dir {settings.policy_dir}: no such folder")
    # here, not at the top: a worker re-imports this module and must not load torch for it
    from agents.planning.registry import DEFAULT_POLICY, planner_files
    from agents.planning.shape_prior.default import FINGERPRINT

    available = {"heuristic"} | {p.stem for p in planner_files(settings.policy_dir)}
    if (settings.policy_dir / FINGERPRINT).is_file():
        available.add(DEFAULT_POLICY)  # built into the cache at first use
    if args.policy is not None and settings.policy not in available:
        parser.error(f"--policy {settings.policy!r} must be one of {sorted(available)}")
    if settings.cell_yaml is not None and not settings.cell_yaml.is_file():
        parser.error(f"--cell-yaml {settings.cell_yaml} does not exist")
    return settings


def prepare_caches(policy_dir: Path) -> None:
    """Build the default shape prior and the condition report's references into the cache
    before any worker starts (once, 1-2 min on a fresh machine): a worker that built them in its
    start-up or first request would hold up the supervisor's health checks and every client
    waiting. A failed build is left to the workers, which then report it (``/health`` 503)
    instead of the service not starting."""
    from agents.planning.registry import DEFAULT_POLICY, planner_files
    from agents.planning.shape_prior.default import FINGERPRINT, default_prior_path
    from agents.policies.errors import PolicyError

    own = any(p.stem == DEFAULT_POLICY for p in planner_files(policy_dir))
    if (Path(policy_dir) / FINGERPRINT).is_file() and not own:
        try:
            default_prior_path()
        except (PolicyError, OSError) as exc:
            print(f"vppservice: the default prior could not be built: {exc}", file=sys.stderr)
    # the condition report's intact references (~14 s at first use), likewise
    from agents.inspection.references import ReferenceAtlas

    try:
        ReferenceAtlas.ensure_cached()
    except OSError as exc:
        print(f"vppservice: the condition references could not be built: {exc}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    settings = _settings(args, parser)
    for name, value in settings.model_dump().items():
        # Secrets stay where they came from (the environment, or a file the workers re-read):
        # str() of a SecretStr is its mask.
        if value is not None and not isinstance(value, SecretStr):
            os.environ[f"VPP_{name.upper()}"] = str(value)
    # The workers' numerical libraries get the torch thread count too (an explicit environment
    # wins): BLAS and OpenMP pools sized to the machine oversubscribe the cores that the workers
    # already share, and their idle threads spin. The Docker image sets OMP_NUM_THREADS=1 alike.
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, str(settings.torch_threads))
    prepare_caches(settings.policy_dir)
    served = dict(
        app="vppservice.app:create_app",
        factory=True,
        host=settings.host,
        port=settings.port,
        workers=settings.workers,
        log_level=settings.log_level,
        # Importing torch, pinocchio and coal can hold the interpreter lock past uvicorn's 5 s
        # default on a loaded machine (seen with --workers 2 at load 18): one setting bounds it.
        timeout_worker_healthcheck=settings.worker_healthcheck_s,
        timeout_graceful_shutdown=settings.graceful_shutdown_s,
    )
    if settings.workers > 1:  # uvicorn.run's own branch, with a supervisor that sees a death
        config = uvicorn.Config(**served)
        Supervisor(config, sockets=[config.bind_socket()]).run()
    else:
        uvicorn.run(**served)
    return 0


if __name__ == "__main__":
    sys.exit(main())
