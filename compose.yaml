# The RoboGPT stack on Docker: `docker compose up --build`, then http://localhost:8000.
# Scale episode workers with `docker compose up --scale worker=N`.
# Images: BASE_IMAGE (the Dockerfile's base, default python:3.11-slim) and REDIS_IMAGE (default
# redis:7.2) come from the environment; scripts/compose-test builds both from Debian's archive on a
# machine that reaches no registry, and runs the stack end to end (docs/compose.md).
# tests/integration/test_compose.py checks this file against the compose spec and against what
# `robogpt up` starts (cli/robogpt_cli/stack.py): same services, ports and environment.
name: robogpt

x-build-args: &build-args
  BASE_IMAGE: ${BASE_IMAGE:-python:3.11-slim}
  TORCH_PIP_ARGS: ${TORCH_PIP_ARGS:-}

x-healthcheck: &healthcheck
  interval: 5s
  timeout: 3s
  retries: 30
  start_period: 20s

services:
  redis:
    image: ${REDIS_IMAGE:-redis:7.2}
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec", "--save", ""]
    volumes:
      - redis-data:/data
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "redis-cli", "ping"]

  planner:
    build: { context: ., target: planner, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      PLANNER_HOST: 0.0.0.0
      PLANNER_PORT: "8001"
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8001/readyz')"]

  perception:
    build: { context: ., target: perception, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      PERCEPTION_HOST: 0.0.0.0
      PERCEPTION_PORT: "8002"
      PERCEPTION_REDIS_URL: redis://redis:6379/0
    depends_on:
      redis: { condition: service_healthy }
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8002/readyz')"]

  replan:
    build: { context: ., target: replan, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      REPLAN_HOST: 0.0.0.0
      REPLAN_PORT: "8003"
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8003/readyz')"]

  simulator:
    build: { context: ., target: simulator, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      SIMULATOR_HOST: 0.0.0.0
      SIMULATOR_PORT: "8004"
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8004/readyz')"]

  orchestrator:
    build: { context: ., target: orchestrator, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      ORCHESTRATOR_HOST: 0.0.0.0
      ORCHESTRATOR_PORT: "8000"
      ORCHESTRATOR_API_TOKEN: ${ORCHESTRATOR_API_TOKEN:-}  # the public API's token; empty: none
      ORCHESTRATOR_REDIS_URL: redis://redis:6379/0
      ORCHESTRATOR_PLANNER_URL: http://planner:8001
      ORCHESTRATOR_PERCEPTION_URL: http://perception:8002
      ORCHESTRATOR_REPLAN_URL: http://replan:8003
      ORCHESTRATOR_SIMULATOR_URL: http://simulator:8004
    ports:
      - "8000:8000"
    depends_on:
      redis: { condition: service_healthy }
      planner: { condition: service_healthy }
      perception: { condition: service_healthy }
      replan: { condition: service_healthy }
      simulator: { condition: service_healthy }
    healthcheck:
      <<: *healthcheck
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz')"]

  # Episode workers: as many as you like (`docker compose up --scale worker=N`); configured as the
  # orchestrator is, less its host and port.
  worker:
    build: { context: ., target: worker, args: *build-args }
    environment:
      ROBOGPT_INTERNAL_TOKEN: ${ROBOGPT_INTERNAL_TOKEN:-}  # the stack's shared secret; empty: none
      ORCHESTRATOR_REDIS_URL: redis://redis:6379/0
      ORCHESTRATOR_PLANNER_URL: http://planner:8001
      ORCHESTRATOR_PERCEPTION_URL: http://perception:8002
      ORCHESTRATOR_REPLAN_URL: http://replan:8003
      ORCHESTRATOR_SIMULATOR_URL: http://simulator:8004
    depends_on:
      orchestrator: { condition: service_healthy }

volumes:
  redis-data:
