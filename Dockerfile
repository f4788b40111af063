# The next-view service: a CPU-only image (torch's CPU build), code owned by root and read-only,
# the shipped policies at /srv/vpp/policies (docker-compose.yml mounts the operator's folder over
# them, read-only: policies change without a rebuild). bench/deploy_smoke.sh builds and runs it.
#
#   docker build --network host -t motorvpp/vppservice:0.2.0 .
#
# Build arguments:
#   BASE_IMAGE         python:3.11-slim, or a registry-free stand-in (docker/make-base.sh)
#   TORCH_INDEX_URL    where torch's CPU wheel comes from; empty: only docker/wheels and PyPI
#   TORCH_CONSTRAINTS  docker/constraints-cpu.txt (torch==2.13.0+cpu: only the CPU build fits);
#                      docker/constraints-gpu.txt for a CUDA image (~6 GB) by choice
#   EXTRAS             pyproject extras to install too (e.g. ray, for compose's ray profile)
# Wheels put in docker/wheels/ (e.g. the CPU torch wheel) are preferred to any index; they stay in
# the build stage. Build arguments are visible in `docker history`: pass no secrets as them.
ARG BASE_IMAGE=python:3.11-slim

FROM ${BASE_IMAGE} AS build
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu
ARG TORCH_CONSTRAINTS=docker/constraints-cpu.txt
ARG EXTRAS=""
ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_ROOT_USER_ACTION=ignore
RUN python3 -m venv /opt/vpp
COPY docker/wheels /tmp/wheels
COPY ${TORCH_CONSTRAINTS} /tmp/constraints.txt
# The dependencies first, from pyproject.toml alone (an empty project), so a code change rebuilds
# only the layer below; then the project itself, non-editable.
COPY pyproject.toml README.md setup.py /src/
# setup.py maps assets/ to the motorvpp_assets package: an empty one stands in for this layer
RUN mkdir -p /src/assets && touch /src/assets/__init__.py \
    && /opt/vpp/bin/pip install --constraint /tmp/constraints.txt --find-links /tmp/wheels \
        ${TORCH_INDEX_URL:+--extra-index-url "$TORCH_INDEX_URL"} "/src${EXTRAS:+[$EXTRAS]}" \
    && /opt/vpp/bin/pip uninstall -y motorvpp
COPY motorgen /src/motorgen
COPY agents /src/agents
COPY vppservice /src/vppservice
# assets/ ships as package data (motorvpp_assets): cell YAML, URDF and meshes, scanners, policies
COPY assets /src/assets
RUN /opt/vpp/bin/pip install --no-deps /src
# The default planner's shape prior and the condition report's intact references are generated,
# not stored in git: built here once (~1-2 min), the prior checked against
# assets/policies/shape_prior.fingerprint.json, both read from this cache.
RUN MOTORVPP_CACHE=/opt/vpp/cache /opt/vpp/bin/python -c \
    "from agents.planning.shape_prior.default import default_prior_path; default_prior_path(); \
from agents.inspection.references import ReferenceAtlas; ReferenceAtlas.ensure_cached()" \
    && rm -rf /opt/vpp/cache/returns-suite

FROM ${BASE_IMAGE}
# libgomp: torch's and Embree's OpenMP runtime (docker/make-base.sh's base has it already).
RUN if ! ldconfig -p | grep -q 'libgomp.so.1 '; then \
        apt-get update && apt-get install -y --no-install-recommends libgomp1 \
        && rm -rf /var/lib/apt/lists/*; fi \
    && echo 'vpp:x:10001:10001:vppservice:/tmp:/usr/sbin/nologin' >> /etc/passwd \
    && echo 'vpp:x:10001:' >> /etc/group
# Root owns everything copied (COPY's default); the service user can read, not rewrite, it.
COPY --from=build /opt/vpp /opt/vpp
COPY assets/policies /srv/vpp/policies
COPY docker/healthcheck.py /usr/local/bin/vpp-healthcheck
ENV PATH=/opt/vpp/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    HOME=/tmp \
    MPLCONFIGDIR=/tmp/matplotlib \
    OMP_NUM_THREADS=1 \
    VPP_HOST=0.0.0.0 \
    VPP_PORT=8000 \
    VPP_POLICY_DIR=/srv/vpp/policies \
    MOTORVPP_CACHE=/opt/vpp/cache \
    VPP_LOG_LEVEL=info
USER vpp
EXPOSE 8000
# The one healthcheck (compose inherits it): GET /health on $VPP_PORT. Loading torch, the
# policies and the cells took 49-54 s on a loaded 2-core machine; start_period only forgives
# failures, so a long one costs nothing once the service is up.
HEALTHCHECK --interval=10s --timeout=5s --start-period=300s --retries=3 CMD ["vpp-healthcheck"]
CMD ["vppservice"]
