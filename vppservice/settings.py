"""Service settings: command-line flags and ``VPP_*`` environment variables (pydantic-settings)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal
from urllib.parse import urlsplit

from pydantic import Field, PrivateAttr, SecretStr, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from agents.planning import DEFAULT_POLICY, POLICY_DIR
from vppservice.auth import check_token, read_token_file

__all__ = ["MAX_BODY_BYTES", "MAX_PLY_POINTS", "MAX_POINTS", "ServiceSettings"]

# A Zivid 2+ frame at 4x4 binning holds at most 612 x 512 = 313,344 points; a controller sends a
# downsampled cumulative cloud. 100,000 points of binary PLY are 1.2 MB; JSON bodies stop at
# ``max_json_bytes`` (1 MiB, ~15,000 points: parsing JSON holds the interpreter lock).
MAX_POINTS = 100_000
# A PLY body is a scanner's own export: up to a full Zivid 2+ frame (2448 x 2048 pixels, NaN where
# a pixel has no depth), voxel-downsampled on the server. With colour, SNR and normals a vertex
# takes 32 bytes: 160 MB for a full frame.
MAX_PLY_POINTS = 2448 * 2048
# The largest PLY body: that full frame with colour, SNR and normals, and room for its header.
MAX_BODY_BYTES = 192 * 1024 * 1024


class ServiceSettings(BaseSettings):
    """Settings of one service process; each field reads ``VPP_<NAME>`` from the environment.

    Attributes:
        host: interface to bind (loopback unless told otherwise).
        port: TCP port.
        workers: uvicorn worker processes.
        policy: the default decision policy's name.
        policy_dir: folder of trained ``.zip`` policies.
        cell_yaml: another cell layout, or None for the default cell.
        scanner: camera model name (its working distance bounds the view distance r).
        cells: cells per process; each request holds one for its whole decision.
        cell_wait_s: how long a request waits for a free cell before a 503 [s].
        max_points: most points of a JSON request, and most points a decision uses: a larger
            (PLY) cloud is voxel-downsampled to the observation's voxel first.
        max_ply_points: most vertices of a PLY body (checked on its header, before its body is
            parsed): a full Zivid 2+ frame by default.
        max_body_bytes: largest request body (a PLY cloud); larger bodies get 413. With
            ``cells + max_queue`` requests admitted at once, their bodies bound the process's
            request memory (see docs/service.md, "Bounded cost").
        max_json_bytes: largest JSON body; larger ones get 413 before they are read. Parsing
            JSON holds the interpreter lock (~0.1 s per MiB on 2 cores), which blocks every other
            request of the process, ``/health`` included; large clouds go as binary PLY.
        max_queue: requests that may wait for a cell beyond those holding one; more get 503.
        retry_after_s: the ``Retry-After`` of a 503 (overloaded or not ready) [s].
        torch_threads: torch intra-op threads of the process (one decision at a time per cell).
        allow_unlocked_policies: load policy files that ``policies.lock`` does not list or whose
            hash changed (they are pickles: the lock file is the trust boundary).
        defer_policies: load a learned policy's model at its first decision, not at start (a
            worker then serves within seconds; the file is checked against its hash again
            right before it is unpickled).
        worker_healthcheck_s: how long uvicorn's supervisor waits for a worker's ping reply
            before killing it [s]; loading torch and the policies can hold the interpreter lock
            past uvicorn's 5 s default on a busy machine.
        graceful_shutdown_s: on SIGTERM, how long in-flight requests may take to finish [s].
        decision_log: write one JSON line per decision (``/next-view``, a session's scan) to
            stderr.
        session_store: where inspection sessions live: "memory" (this process only) or a
            ``redis://host:port/db`` URL (shared by every worker and replica). Left out of the
            settings' repr: a URL may carry the Redis password.
        session_store_password_file: a file holding the Redis password (a Docker secret: the
            same file the Redis container reads), so the URL need not carry it.
        session_ttl_s: a session idle for this long expires [s].
        seed: seed of the observation sampling and the fallback search.
        goal_pct: the coverage goal an answer's ``done`` is about [% of the coverable surface].
        stop_confidence: how sure the coverage estimate must be that the goal is reached before
            an answer says ``done`` (its one-sided lower bound; ``agents.inspection.stop``).
        max_scans: the scan cap: ``done`` (reason "scan_cap") after this many scans.
        log_level: uvicorn's log level (``info`` logs each request: what ``docker logs`` shows).
        api_token: the token every route but ``/livez`` and ``/health`` requires
            (``Authorization: Bearer <token>``; ``vppservice.auth``).
        api_token_file: a file of tokens, one a line (``#`` comments), each accepted: two
            listed at once rotate a token without refusing a client.
        insecure: bind a non-loopback interface without a token (the CLI refuses otherwise).
    """

    # hide_input_in_errors: a refused setting's error (a worker's traceback, the CLI's line)
    # would otherwise print every input value, the tokens and the store URL among them.
    model_config = SettingsConfigDict(env_prefix="VPP_", extra="ignore", hide_input_in_errors=True)

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    workers: int = Field(1, ge=1, le=64)
    policy: str = DEFAULT_POLICY
    policy_dir: Path = POLICY_DIR
    cell_yaml: Path | None = None
    scanner: str = "zivid2plus_m60"
    cells: int = Field(2, ge=1, le=64)
    cell_wait_s: float = Field(10.0, gt=0.0)
    max_points: int = Field(MAX_POINTS, ge=1)
    max_ply_points: int = Field(MAX_PLY_POINTS, ge=1)
    max_body_bytes: int = Field(MAX_BODY_BYTES, ge=1024)
    max_json_bytes: int = Field(1024 * 1024, ge=1024)
    max_queue: int = Field(16, ge=0)
    retry_after_s: int = Field(1, ge=1)
    torch_threads: int = Field(1, ge=1, le=256)
    allow_unlocked_policies: bool = False
    defer_policies: bool = True
    worker_healthcheck_s: int = Field(60, ge=1)
    graceful_shutdown_s: int = Field(30, ge=1)
    decision_log: bool = True
    session_store: str = Field("memory", pattern=r"^(memory|rediss?://.+)$", repr=False)
    session_store_password_file: Path | None = None
    session_ttl_s: float = Field(1800.0, gt=0.0)
    seed: int = 0
    goal_pct: float = Field(90.0, gt=0.0, le=100.0)
    stop_confidence: float = Field(0.98, gt=0.5, lt=1.0)
    max_scans: int = Field(10, ge=1)
    log_level: Literal["critical", "error", "warning", "info", "debug", "trace"] = "warning"
    api_token: SecretStr | None = None
    api_token_file: Path | None = None
    insecure: bool = False

    _tokens: tuple[SecretStr, ...] = PrivateAttr(())
    _store_password: SecretStr | None = PrivateAttr(None)

    @model_validator(mode="after")
    def _read_secrets(self) -> ServiceSettings:
        """Read and check the token and password files once, where the settings enter."""
        if self.api_token is not None and not self.api_token.get_secret_value():
            self.api_token = None  # ``VPP_API_TOKEN=`` (compose's ``${VPP_API_TOKEN:-}``): unset
        tokens = [] if self.api_token is None else [
            check_token(self.api_token.get_secret_value(), "VPP_API_TOKEN")]  # fmt: skip
        if self.api_token_file is not None:
            tokens += read_token_file(self.api_token_file)
        self._tokens = tuple(SecretStr(t) for t in dict.fromkeys(tokens))
        if self.session_store_password_file is not None:
            self._store_password = SecretStr(_read_password(self.session_store_password_file,
                                                            self.session_store))  # fmt: skip
        return self

    @property
    def api_tokens(self) -> tuple[SecretStr, ...]:
        """Every accepted token (none: authentication is off)."""
        return self._tokens

    @property
    def session_store_password(self) -> SecretStr | None:
        """The Redis password of ``session_store_password_file`` (None: none, or in the URL)."""
        return self._store_password


def _read_password(path: Path, store: str) -> str:
    if not store.startswith("redis"):
        raise ValueError(f"a session store password file ({path}) needs a redis:// session store")
    if urlsplit(store).password is not None:
        raise ValueError(f"the session store URL carries a password already; drop it or {path}")
    try:
        password = path.read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"password file {path}: {getattr(exc, 'strerror', None) or exc}") from None
    if not password or "\n" in password:
        raise ValueError(f"password file {path} must hold one line: the password")
    return password
