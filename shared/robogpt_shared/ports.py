"""The ports: what the agent needs of each downstream service, one Protocol per service.

The typed HTTP clients (robogpt_shared.clients) implement them, and so does each service's own
in-process adapter (`robogpt_<service>.inprocess`), which calls the service object with no HTTP.
The agent (robogpt_orchestrator.agent) is typed against these and never knows which it has. Every
port has the kit's lifecycle: `warmup()`, `ready()`, `aclose()`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameRequest,
    FrameResponse,
    MapResponse,
)
from robogpt_shared.contracts.planner import BackendsResponse, PlanRequest, PlanResponse
from robogpt_shared.contracts.replan import ReplanRequest, ReplanResponse
from robogpt_shared.contracts.simulator import (
    Action,
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepResult,
    TrajectoryListResponse,
)
from robogpt_shared.kit.lifecycle import Lifecycle


@runtime_checkable
class SimulatorPort(Lifecycle, Protocol):
    async def reset(self, request: ResetRequest) -> ResetResponse: ...

    async def step(self, episode_id: str, action: Action) -> StepResult: ...

    async def state(self, episode_id: str) -> StateResponse: ...

    async def goal(self, episode_id: str) -> GoalResponse: ...

    async def topdown(self, episode_id: str) -> bytes: ...

    async def close_episode(self, episode_id: str) -> None: ...

    async def trajectories(self, split: str) -> TrajectoryListResponse: ...


@runtime_checkable
class PerceptionPort(Lifecycle, Protocol):
    async def create_map(self, episode_id: str, request: CreateMapRequest) -> CreateMapResponse: ...

    async def post_frame(self, episode_id: str, frame: FrameRequest) -> FrameResponse: ...

    async def get_map(self, episode_id: str) -> MapResponse: ...

    async def delete_map(self, episode_id: str) -> DeleteMapResponse: ...


@runtime_checkable
class PlannerPort(Lifecycle, Protocol):
    async def plan(self, request: PlanRequest) -> PlanResponse: ...

    async def backends(self) -> BackendsResponse: ...


@runtime_checkable
class ReplanPort(Lifecycle, Protocol):
    async def replan(self, request: ReplanRequest) -> ReplanResponse: ...
