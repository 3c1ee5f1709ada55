"""The in-process stack: every service built once in this process (models load once), composed
into the agent's Downstream bundle from each service's own adapter (`robogpt_<service>.inprocess`).

This is the composition root for `robogpt eval`, the benchmarks and the tests: it may import every
service, which no service package may (tests/architecture/test_imports.py).
"""

from __future__ import annotations

from functools import cached_property

from robogpt_orchestrator.agent.downstream import Downstream
from robogpt_perception.inprocess import InProcessPerceptionClient
from robogpt_perception.settings import PerceptionSettings
from robogpt_planner.inprocess import InProcessPlannerClient
from robogpt_replan.inprocess import InProcessReplanClient
from robogpt_shared import geometry
from robogpt_simulator.inprocess import InProcessSimulatorClient

IN_PROCESS_FRAMES = 12  # a step's frame, and the held-object copy of it, for a few steps


class InProcessFactory:
    """Builds each service once, when first asked for (models load once), and hands out bundles for a
    perception backend."""

    def __init__(self, redis_url: str, *, key_prefix: str = "robogpt:agent:perception:") -> None:
        geometry.RECENT.size = IN_PROCESS_FRAMES  # frames encoded here are decoded here: keep them
        self.redis_url = redis_url
        self.key_prefix = key_prefix
        self._perception: dict[str, InProcessPerceptionClient] = {}

    @cached_property
    def simulator(self) -> InProcessSimulatorClient:
        return InProcessSimulatorClient()

    @cached_property
    def planner(self) -> InProcessPlannerClient:
        return InProcessPlannerClient()

    @cached_property
    def replan(self) -> InProcessReplanClient:
        return InProcessReplanClient()

    def perception(self, backend: str) -> InProcessPerceptionClient:
        if backend not in self._perception:
            settings = PerceptionSettings(redis_url=self.redis_url, key_prefix=self.key_prefix, backend=backend)
            self._perception[backend] = InProcessPerceptionClient(settings=settings)
        return self._perception[backend]

    async def bundle(self, perception_backend: str = "gt") -> Downstream:
        perception = self.perception(perception_backend)
        for port in (self.simulator, perception, self.planner, self.replan):
            await port.warmup()  # once each: the adapters remember it
        return Downstream(self.simulator, perception, self.planner, self.replan)

    async def aclose(self) -> None:
        built = [self.__dict__[name] for name in ("simulator", "planner", "replan") if name in self.__dict__]
        for port in (*built, *self._perception.values()):
            await port.aclose()
