"""What `robogpt up` starts: Redis and the five services, their ports and environment.

This table is the one description of the local stack; `compose.yaml` is tested against it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ServiceSpec:
    name: str
    env_prefix: str
    default_port: int
    needs_redis: bool = False
    depends_on: tuple[str, ...] = ()


SERVICES: tuple[ServiceSpec, ...] = (
    ServiceSpec("planner", "PLANNER_", 8001),
    ServiceSpec("perception", "PERCEPTION_", 8002, needs_redis=True),
    ServiceSpec("replan", "REPLAN_", 8003),
    ServiceSpec("simulator", "SIMULATOR_", 8004),
    ServiceSpec(
        "orchestrator", "ORCHESTRATOR_", 8000, needs_redis=True,
        depends_on=("planner", "perception", "replan", "simulator"),
    ),
)
BY_NAME = {s.name: s for s in SERVICES}
WORKER_OF = BY_NAME["orchestrator"]  # a worker is configured exactly as the orchestrator, less host/port


def service_env(spec: ServiceSpec, *, hosts: dict[str, str], ports: dict[str, int], redis_url: str) -> dict[str, str]:
    """The environment a service is started with (`hosts`: name → host it is reached at)."""
    env = {f"{spec.env_prefix}HOST": hosts["_bind"], f"{spec.env_prefix}PORT": str(ports[spec.name])}
    if spec.needs_redis:
        env[f"{spec.env_prefix}REDIS_URL"] = redis_url
    for dep in spec.depends_on:
        env[f"{spec.env_prefix}{dep.upper()}_URL"] = f"http://{hosts[dep]}:{ports[dep]}"
    return env


def worker_env(*, hosts: dict[str, str], ports: dict[str, int], redis_url: str) -> dict[str, str]:
    """The environment an episode worker (`robogpt worker`) is started with."""
    return as_worker_env(service_env(WORKER_OF, hosts=hosts, ports=ports, redis_url=redis_url))


def as_worker_env(orchestrator_env: dict[str, str]) -> dict[str, str]:
    """The orchestrator's environment less what only a server needs (its host and port)."""
    server = {f"{WORKER_OF.env_prefix}HOST", f"{WORKER_OF.env_prefix}PORT"}
    return {k: v for k, v in orchestrator_env.items() if k not in server}
