"""The four services an episode talks to, behind one bundle typed against the ports
(robogpt_shared.ports): the typed HTTP clients, or the services' own in-process adapters.

The agent never knows which it has. The worker builds the HTTP bundle here; the in-process bundle
(`robogpt eval`, the benchmarks) is composed outside every service, in robogpt_cli.inprocess.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

from robogpt_shared.clients.perception import PerceptionClient
from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.clients.replan import ReplanClient
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.ports import PerceptionPort, PlannerPort, ReplanPort, SimulatorPort


@dataclass
class Downstream:
    simulator: SimulatorPort
    perception: PerceptionPort
    planner: PlannerPort
    replan: ReplanPort
    closers: list[Callable[[], Awaitable[None]]] = field(default_factory=list)

    async def aclose(self) -> None:
        for close in self.closers:
            await close()


def http_downstream(*, simulator_url: str, perception_url: str, planner_url: str, replan_url: str,
                    timeout: float = 30.0, retries: int = 2, token: str | None = None) -> Downstream:
    headers = {"Authorization": f"Bearer {token}"} if token else None
    simulator = SimulatorClient(simulator_url, timeout=timeout, retries=retries, headers=headers)
    perception = PerceptionClient(perception_url, timeout=timeout, retries=retries, headers=headers)
    planner = PlannerClient(planner_url, timeout=timeout, retries=retries, headers=headers)
    replan = ReplanClient(replan_url, timeout=timeout, retries=retries, headers=headers)
    clients = (simulator, perception, planner, replan)
    return Downstream(simulator, perception, planner, replan, closers=[c.aclose for c in clients])
