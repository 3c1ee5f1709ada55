"""The four services an episode talks to, behind one bundle: over HTTP (the typed clients) or in process.

Each client has the same async methods either way, so the agent never knows which it has:
simulator (reset, step, close_episode), perception (create_map, post_frame, get_map, delete_map),
planner (plan), replan (replan). The in-process bundle builds the services themselves (no FastAPI,
no sockets) and is what `robogpt eval` and the benchmarks use; the worker uses HTTP.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from robogpt_shared.clients.perception import PerceptionClient
from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.clients.replan import ReplanClient
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.contracts.perception import CreateMapRequest, FrameRequest


@dataclass
class Downstream:
    simulator: Any
    perception: Any
    planner: Any
    replan: Any
    closers: list[Any] = field(default_factory=list)

    async def aclose(self) -> None:
        for c in self.closers:
            await c()


def http_downstream(*, simulator_url: str, perception_url: str, planner_url: str, replan_url: str,
                    timeout: float = 30.0, retries: int = 2, token: str | None = None) -> Downstream:
    headers = {"Authorization": f"Bearer {token}"} if token else None
    clients = [
        SimulatorClient(simulator_url, timeout=timeout, retries=retries, headers=headers),
        PerceptionClient(perception_url, timeout=timeout, retries=retries, headers=headers),
        PlannerClient(planner_url, timeout=timeout, retries=retries, headers=headers),
        ReplanClient(replan_url, timeout=timeout, retries=retries, headers=headers),
    ]
    return Downstream(*clients, closers=[c.aclose for c in clients])


class _InProcessPerception:
    """PerceptionService with the typed client's method names."""

    def __init__(self, service: Any) -> None:
        self._s = service

    async def create_map(self, episode_id: str, request: CreateMapRequest):
        return await self._s.create_map(episode_id, CreateMapRequest.model_validate(request.model_dump()))

    async def post_frame(self, episode_id: str, frame: FrameRequest):
        return await self._s.process_frame(episode_id, frame)

    async def get_map(self, episode_id: str):
        return await self._s.get_map(episode_id)

    async def delete_map(self, episode_id: str):
        return await self._s.delete_map(episode_id)


class _InProcessService:
    """A service object called directly for the one method the agent needs."""

    def __init__(self, service: Any, method: str) -> None:
        self._call = getattr(service, method)
        setattr(self, method, self._call_async)

    async def _call_async(self, request: Any):
        return await self._call(request)


IN_PROCESS_FRAMES = 12  # a step's frame, and the held-object copy of it, for a few steps


class InProcessFactory:
    """Builds the services once (models load once) and hands out bundles for a perception backend."""

    def __init__(self, redis_url: str, *, key_prefix: str = "robogpt:agent:perception:") -> None:
        from robogpt_shared import geometry

        geometry.RECENT.size = IN_PROCESS_FRAMES  # frames encoded here are decoded here: keep them
        self.redis_url = redis_url
        self.key_prefix = key_prefix
        self._cache: dict[str, Any] = {}

    def _once(self, name: str, build):
        if name not in self._cache:
            self._cache[name] = build()
        return self._cache[name]

    def _perception(self, backend: str):
        def build():
            from redis.asyncio import Redis
            from robogpt_perception.backends import build_backend
            from robogpt_perception.service import PerceptionService
            from robogpt_perception.settings import PerceptionSettings
            from robogpt_perception.store import RedisMapStore

            settings = PerceptionSettings(redis_url=self.redis_url, key_prefix=self.key_prefix, backend=backend)
            impl = build_backend(backend, threads=1) if backend != "gt" else build_backend("gt")
            if hasattr(impl, "warm_up"):
                impl.warm_up()
            redis = Redis.from_url(self.redis_url)
            return PerceptionService(settings, RedisMapStore(redis, prefix=self.key_prefix, ttl_s=3600), impl)

        return _InProcessPerception(self._once(f"perception:{backend}", build))

    async def bundle(self, perception_backend: str = "gt") -> Downstream:
        from robogpt_simulator.inprocess import InProcessSimulatorClient

        sim = self._once("simulator", InProcessSimulatorClient)
        planner = self._once("planner", self._build_planner)
        replan = self._once("replan", self._build_replan)
        if not getattr(planner, "_warm", False):
            await planner.warmup()
            planner._warm = True
        if not getattr(replan, "_warm", False):
            await replan.warmup()
            replan._warm = True
        return Downstream(sim, self._perception(perception_backend), _InProcessService(planner, "plan"),
                          _InProcessService(replan, "replan"))

    @staticmethod
    def _build_planner():
        from robogpt_planner.main import build_service
        from robogpt_planner.settings import PlannerSettings

        return build_service(PlannerSettings())

    @staticmethod
    def _build_replan():
        from robogpt_replan.main import build_service
        from robogpt_replan.settings import ReplanSettings

        return build_service(ReplanSettings(torch_threads=1))
