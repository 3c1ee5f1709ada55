# One multi-target Dockerfile: `docker build --target planner .` (compose.yaml builds each target).
# CPU-only by default. For a CPU build of torch from another index, pass
#   --build-arg TORCH_PIP_ARGS="--index-url <your CPU wheel index>"
# BASE_IMAGE: any Debian-like image whose `python` and `pip` are Python 3.11 on PATH (scripts/compose-test
# builds one from Debian's archive, for machines that reach no registry; docs/compose.md).
# Behind a TLS-intercepting proxy, give pip the proxy's CA bundle as the build secret `pip_ca`
# (`--secret id=pip_ca,src=/etc/ssl/certs/ca-certificates.crt`): it is mounted only while pip runs,
# never stored in the image. Without the secret, pip uses its own CA bundle.
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE} AS base
ARG TORCH_PIP_ARGS=""
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 \
    ROBOGPT_DATA_DIR=/app/data
WORKDIR /app
RUN --mount=type=secret,id=pip_ca \
    if [ -s /run/secrets/pip_ca ]; then export PIP_CERT=/run/secrets/pip_ca; fi; \
    pip install ${TORCH_PIP_ARGS} torch==2.13.0
# The dependencies first, from the pyproject files alone: a code change rebuilds only the layers
# below, not this one (scripts/compose/requirements.py reads the files; robogpt-* are left out).
ARG PACKAGES="./shared ./services/planner[ml] ./services/perception ./services/replan ./services/simulator ./services/orchestrator ./cli"
COPY scripts/compose/requirements.py /tmp/requirements.py
COPY shared/pyproject.toml shared/
COPY services/planner/pyproject.toml services/planner/
COPY services/perception/pyproject.toml services/perception/
COPY services/replan/pyproject.toml services/replan/
COPY services/simulator/pyproject.toml services/simulator/
COPY services/orchestrator/pyproject.toml services/orchestrator/
COPY cli/pyproject.toml cli/
RUN --mount=type=secret,id=pip_ca \
    if [ -s /run/secrets/pip_ca ]; then export PIP_CERT=/run/secrets/pip_ca; fi; \
    python /tmp/requirements.py ${PACKAGES} > /tmp/requirements.txt && pip install -r /tmp/requirements.txt
COPY shared/ shared/
COPY services/ services/
COPY data/ data/
COPY cli/ cli/
# Non-editable installs: package data and weights travel in the wheels; the ALFRED files are /app/data.
RUN --mount=type=secret,id=pip_ca \
    if [ -s /run/secrets/pip_ca ]; then export PIP_CERT=/run/secrets/pip_ca; fi; \
    pip install --no-deps ${PACKAGES} && pip check
RUN useradd --create-home robogpt
USER robogpt

FROM base AS planner
EXPOSE 8001
CMD ["python", "-m", "robogpt_shared.kit.serve", "planner"]

FROM base AS perception
EXPOSE 8002
CMD ["python", "-m", "robogpt_shared.kit.serve", "perception"]

FROM base AS replan
EXPOSE 8003
CMD ["python", "-m", "robogpt_shared.kit.serve", "replan"]

FROM base AS simulator
EXPOSE 8004
CMD ["python", "-m", "robogpt_shared.kit.serve", "simulator"]

FROM base AS orchestrator
EXPOSE 8000
CMD ["python", "-m", "robogpt_shared.kit.serve", "orchestrator"]

FROM base AS worker
CMD ["robogpt", "worker"]
