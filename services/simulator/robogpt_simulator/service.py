"""The simulator service: many live episodes, each one simulator instance (no FastAPI here)."""

from __future__ import annotations

import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable

from robogpt_shared.contracts.simulator import (
    Action,
    EpisodeNotFound,
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepResult,
    TrajectoryListResponse,
)

from robogpt_simulator.backends.base import Simulator
from robogpt_simulator.dataset import load_split


class SimulatorService:
    def __init__(self, factory: Callable[[str], Simulator], *, trajectories_dir: str, max_episodes: int = 64) -> None:
        self._factory = factory
        self.trajectories_dir = trajectories_dir
        self.max_episodes = max_episodes
        self._episodes: OrderedDict[str, tuple[Simulator, threading.Lock]] = OrderedDict()
        self._lock = threading.Lock()

    def _get(self, episode_id: str) -> tuple[Simulator, threading.Lock]:
        with self._lock:
            entry = self._episodes.get(episode_id)
            if entry is None:
                raise EpisodeNotFound(f"no live episode {episode_id!r}", detail={"episode_id": episode_id})
            self._episodes.move_to_end(episode_id)
            return entry

    def reset(self, request: ResetRequest) -> ResetResponse:
        episode_id = uuid.uuid4().hex
        sim = self._factory(episode_id)
        obs = sim.reset(seed=request.seed, options=request)  # raises before anything is stored
        with self._lock:
            self._episodes[episode_id] = (sim, threading.Lock())
            while len(self._episodes) > self.max_episodes:
                _, (old, _) = self._episodes.popitem(last=False)
                old.close()
        info = sim.info
        return ResetResponse(episode_id=episode_id, scene=info.scene, goal=info.goal, goal_text=info.goal_text,
                             expert_path_length=info.expert_path_length, observation=obs)

    def step(self, episode_id: str, action: Action) -> StepResult:
        sim, lock = self._get(episode_id)
        with lock:
            return sim.step(action)

    def state(self, episode_id: str) -> StateResponse:
        sim, lock = self._get(episode_id)
        with lock:
            return sim.state()

    def goal(self, episode_id: str) -> GoalResponse:
        sim, lock = self._get(episode_id)
        with lock:
            info, status, steps = sim.info, sim.goal_status(), sim.state().steps
        return GoalResponse(episode_id=episode_id, goal=info.goal, status=status,
                            expert_path_length=info.expert_path_length, steps=steps)

    def topdown(self, episode_id: str) -> bytes:
        from robogpt_simulator.topdown import topdown_png

        sim, lock = self._get(episode_id)
        with lock:
            return topdown_png(sim.episode.world)

    def close(self, episode_id: str) -> None:
        with self._lock:
            entry = self._episodes.pop(episode_id, None)
        if entry is None:
            raise EpisodeNotFound(f"no live episode {episode_id!r}", detail={"episode_id": episode_id})
        entry[0].close()

    def trajectories(self, split: str) -> TrajectoryListResponse:
        return TrajectoryListResponse(split=split, ids=sorted(load_split(split, self.trajectories_dir)))

    async def ready(self) -> None:
        load_split("valid_seen", self.trajectories_dir)
