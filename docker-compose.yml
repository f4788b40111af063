# The next-view service as deployed: the service (VPP_WORKERS uvicorn workers), Redis for
# inspection sessions shared by the workers, and, with `--profile ray`, a Ray head and worker.
#
#   docker compose up -d --build           then    curl http://127.0.0.1:8000/health
#   docker compose --profile ray up -d     adds the Ray head/worker (image built with EXTRAS=ray)
#
# The image's HEALTHCHECK (docker/healthcheck.py, following VPP_PORT) is inherited, not repeated.
# Policies: ./assets/policies is mounted over the image's copy, read-only; replacing a .zip (and
# its line in policies.lock) and `docker compose restart vppservice` swaps it without a rebuild.
# bench/deploy_smoke.sh runs this file with docker/compose.host-network.yml on top.
services:
  vppservice:
    build:
      context: .
      args:
        BASE_IMAGE: ${BASE_IMAGE:-python:3.11-slim}
        TORCH_INDEX_URL: ${TORCH_INDEX_URL-https://download.pytorch.org/whl/cpu}
        EXTRAS: ${EXTRAS:-}
    image: motorvpp/vppservice:0.1.0
    ports:
      - "127.0.0.1:${VPP_PORT:-8000}:${VPP_PORT:-8000}"   # host loopback only; widen deliberately
    environment:
      VPP_PORT: ${VPP_PORT:-8000}
      VPP_WORKERS: ${VPP_WORKERS:-2}
      VPP_CELLS: "2"
      VPP_POLICY: ${VPP_POLICY:-shape_prior}   # a shipped policy; "heuristic" needs no file
      VPP_LOG_LEVEL: ${VPP_LOG_LEVEL:-info}
      VPP_SESSION_STORE: redis://redis:6379/0   # 2 workers: sessions must be shared
    volumes:
      - ${VPP_POLICY_SOURCE:-./assets/policies}:/srv/vpp/policies:ro
    depends_on:
      - redis
    read_only: true                 # code and policies cannot be rewritten, even by root
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    mem_limit: ${VPP_MEM_LIMIT:-3g}  # ~0.55 GB per worker measured, plus the supervisor
    stop_grace_period: 30s
    # A missing policy no longer exits (/health says "degraded"); what still exits is a
    # configuration error (exit 2, one line in `docker logs`): retried 5 times, then left stopped.
    restart: on-failure:5

  redis:
    image: ${VPP_REDIS_IMAGE:-redis:7.2-alpine}
    command: ["redis-server", "--save", "", "--appendonly", "no", "--port", "${VPP_REDIS_PORT:-6379}"]
    read_only: true
    mem_limit: 256m
    restart: unless-stopped

  ray-head:
    profiles: [ray]
    image: motorvpp/vppservice:0.1.0
    command: ["ray", "start", "--head", "--block", "--port=6380", "--dashboard-host=127.0.0.1"]
    tmpfs:
      - /tmp
    mem_limit: 4g
    shm_size: 1g

  ray-worker:
    profiles: [ray]
    image: motorvpp/vppservice:0.1.0
    command: ["ray", "start", "--address=ray-head:6380", "--block"]
    depends_on:
      - ray-head
    tmpfs:
      - /tmp
    mem_limit: 4g
    shm_size: 1g
