# One multi-target Dockerfile: `docker build --target planner .` (compose.yaml builds each target).
# CPU-only by default. For a CPU build of torch from another index, pass
#   --build-arg TORCH_PIP_ARGS="--index-url <your CPU wheel index>"
FROM python:3.11-slim AS base
ARG TORCH_PIP_ARGS=""
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 \
    ROBOGPT_DATA_DIR=/app/data
WORKDIR /app
RUN pip install ${TORCH_PIP_ARGS} torch==2.13.0
COPY shared/ shared/
COPY services/ services/
COPY data/ data/
COPY cli/ cli/
RUN pip install ./shared "./services/planner[ml]" ./services/perception ./services/replan \
        ./services/simulator ./services/orchestrator ./cli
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
