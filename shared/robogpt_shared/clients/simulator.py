"""Typed async client of the simulator service (services/simulator).

    POST   /episodes                    ResetRequest  -> ResetResponse (201)
    POST   /episodes/{id}/step          StepRequest   -> StepResult
    GET    /episodes/{id}/state                       -> StateResponse
    GET    /episodes/{id}/goal                        -> GoalResponse
    GET    /episodes/{id}/topdown.png                 -> PNG bytes
    DELETE /episodes/{id}
    GET    /trajectories/{split}                      -> TrajectoryListResponse
    GET    /backends                                  -> BackendListResponse

Reading calls are retried on 502/503/504; reset and step are not (a step is not idempotent).
Errors come back as the classes of robogpt_shared.contracts.simulator (`InvalidAction`,
`UnknownObject`, `EpisodeNotFound`, `CorruptTrajectory`, ...). The in-process client
(robogpt_simulator.inprocess.InProcessSimulatorClient) has the same methods.
"""

from __future__ import annotations

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.simulator import (
    Action,
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepRequest,
    StepResult,
    TrajectoryListResponse,
)
from robogpt_shared.kit.client import ServiceClient


class SimulatorClient(ServiceClient):
    service = "simulator"

    async def reset(self, request: ResetRequest) -> ResetResponse:
        return await self.request("POST", "/episodes", json=request, response_model=ResetResponse)

    async def step(self, episode_id: str, action: Action) -> StepResult:
        return await self.request("POST", f"/episodes/{episode_id}/step", json=StepRequest(action=action),
                                  response_model=StepResult)

    async def state(self, episode_id: str) -> StateResponse:
        return await self.request("GET", f"/episodes/{episode_id}/state", response_model=StateResponse, idempotent=True)

    async def goal(self, episode_id: str) -> GoalResponse:
        return await self.request("GET", f"/episodes/{episode_id}/goal", response_model=GoalResponse, idempotent=True)

    async def topdown(self, episode_id: str) -> bytes:
        response = await self._http.get(f"/episodes/{episode_id}/topdown.png")
        if not response.is_success:
            raise self._error(response)
        return response.content

    async def close_episode(self, episode_id: str) -> None:
        await self.request("DELETE", f"/episodes/{episode_id}")

    async def trajectories(self, split: str) -> TrajectoryListResponse:
        return await self.request("GET", f"/trajectories/{split}", response_model=TrajectoryListResponse,
                                  idempotent=True)

    async def backends(self) -> BackendListResponse:
        return await self.request("GET", "/backends", response_model=BackendListResponse, idempotent=True)
