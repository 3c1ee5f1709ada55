"""The one interface every simulator backend implements (built-in, AI2-THOR).

Gymnasium's lifecycle with AI2-THOR's vocabulary: `reset(seed, options) -> Observation`,
`step(action) -> StepResult`. A failed physical action comes back as data (`action_success`
False, `error_message`); a malformed action raises `InvalidAction`; stepping before a reset
raises `EpisodeNotStarted`, after the end `EpisodeOver`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from robogpt_shared.contracts.simulator import (
    Action,
    GoalSpec,
    GoalStatus,
    Observation,
    ResetRequest,
    StateResponse,
    StepResult,
)

from robogpt_simulator.backends.limits import MAX_FAILURES, MAX_STEPS

__all__ = ["MAX_FAILURES", "MAX_STEPS", "EpisodeInfo", "Simulator"]


@dataclass(frozen=True)
class EpisodeInfo:
    episode_id: str
    scene: str
    goal: GoalSpec
    goal_text: str | None
    expert_path_length: int | None


@runtime_checkable
class Simulator(Protocol):
    name: str

    def reset(self, seed: int | None = None, options: ResetRequest | None = None) -> Observation: ...

    def step(self, action: Action) -> StepResult: ...

    def state(self) -> StateResponse: ...

    def goal_status(self) -> GoalStatus: ...

    @property
    def info(self) -> EpisodeInfo | None: ...

    def close(self) -> None: ...
