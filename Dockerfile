# The next-view service, built from the repository, with the shipped policies (assets/policies)
# baked in. docker-compose.yml mounts the host's assets/policies over them, read-only, so trained
# policies swap in without a rebuild; the service runs as uid 10001, so mounted files must be
# readable by others (vpp-train writes them 0666 less the umask). A missing default policy is
# reported by /health; VPP_POLICY=heuristic needs no file.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# libgomp: torch's and embree's OpenMP runtime.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libgomp1 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 --shell /usr/sbin/nologin vpp

WORKDIR /app
COPY pyproject.toml README.md ./
COPY motorgen motorgen
COPY agents agents
COPY vppservice vppservice
COPY assets assets
# Editable, so the code finds assets/ (cell YAML, URDF, scanners, policies) beside it in /app.
# The service runs on the CPU: point PIP_EXTRA_INDEX_URL at a CPU-only torch wheel index
# (docker compose build --build-arg PIP_EXTRA_INDEX_URL=...) to avoid torch's multi-GB CUDA build.
ARG PIP_EXTRA_INDEX_URL=""
RUN PIP_EXTRA_INDEX_URL="${PIP_EXTRA_INDEX_URL}" pip install -e . \
    && mkdir -p /app/assets/policies \
    && chown -R vpp:vpp /app

USER vpp
# Inside the container the service must listen on all interfaces for the port mapping to reach
# it; docker-compose.yml publishes the port on the host's loopback only.
ENV VPP_HOST=0.0.0.0 \
    VPP_PORT=8000 \
    VPP_POLICY_DIR=/app/assets/policies
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=4).status != 200)"]
CMD ["vppservice"]
