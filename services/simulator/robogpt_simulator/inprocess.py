"""The in-process client: the same async methods as robogpt_shared.clients.simulator.SimulatorClient,
calling a SimulatorService directly (no HTTP), with the same errors and the same wire models. It is a
`robogpt_shared.ports.SimulatorPort` (with the kit's lifecycle: nothing to warm up, always ready)."""

from __future__ import annotations

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.simulator import (
    Action,
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepResult,
    TrajectoryListResponse,
)
from robogpt_shared.kit.lifecycle import InProcessAdapter

from robogpt_simulator.service import SimulatorService
from robogpt_simulator.settings import SimulatorSettings


class InProcessSimulatorClient(InProcessAdapter):
    service = "simulator"

    def __init__(self, service: SimulatorService | None = None, settings: SimulatorSettings | None = None) -> None:
        if service is None:
            from robogpt_simulator.main import build_service

            service = build_service(settings or SimulatorSettings())
        self._service = service

    # the lifecycle is the kit's defaults: nothing to load (the built-in simulator reads a
    # trajectory when an episode starts), nothing to close

    async def reset(self, request: ResetRequest) -> ResetResponse:
        return self._service.reset(ResetRequest.model_validate(request.model_dump()))

    async def step(self, episode_id: str, action: Action) -> StepResult:
        return self._service.step(episode_id, Action.model_validate(action.model_dump()))

    async def state(self, episode_id: str) -> StateResponse:
        return self._service.state(episode_id)

    async def goal(self, episode_id: str) -> GoalResponse:
        return self._service.goal(episode_id)

    async def topdown(self, episode_id: str) -> bytes:
        return self._service.topdown(episode_id)

    async def close_episode(self, episode_id: str) -> None:
        self._service.close(episode_id)

    async def trajectories(self, split: str) -> TrajectoryListResponse:
        return self._service.trajectories(split)

    async def backends(self) -> BackendListResponse:
        return self._service.backends()
