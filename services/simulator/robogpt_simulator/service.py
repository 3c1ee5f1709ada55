"""The simulator service: many live episodes, each one simulator instance (no FastAPI here).

An episode is held under a lease of `lease_s` seconds that every call on it renews (reset, step,
state, goal, topdown). At `max_episodes` a reset first drops the episodes whose lease ran out (a
dead worker's); if every slot is still leased it is refused with `at_capacity` (503, Retry-After:
when the first lease runs out). A live, leased episode is never evicted.
"""

from __future__ import annotations

import math
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.simulator import (
    Action,
    AtCapacity,
    EpisodeNotFound,
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepResult,
    TrajectoryListResponse,
)

from robogpt_simulator.backends.base import Simulator
from robogpt_simulator.backends.registry import SIMULATORS
from robogpt_shared.alfred import load_split


@dataclass
class _Live:
    sim: Simulator
    expires: float
    lock: threading.Lock = field(default_factory=threading.Lock)


class SimulatorService:
    def __init__(self, factory: Callable[[str], Simulator], *, trajectories_dir: str, max_episodes: int = 64,
                 lease_s: float = 300.0, clock: Callable[[], float] = time.monotonic,
                 backend: str = "builtin") -> None:
        self._factory = factory
        self.backend = backend  # the registry name `factory` builds (GET /backends' `active`)
        self.trajectories_dir = trajectories_dir
        self.max_episodes = max_episodes
        self.lease_s = lease_s
        self._clock = clock
        self._episodes: dict[str, _Live] = {}
        self._lock = threading.Lock()

    def _get(self, episode_id: str) -> tuple[Simulator, threading.Lock]:
        with self._lock:
            live = self._episodes.get(episode_id)
            if live is None or live.expires <= self._clock():
                raise EpisodeNotFound(f"no live episode {episode_id!r}", detail={"episode_id": episode_id})
            live.expires = self._clock() + self.lease_s
            return live.sim, live.lock

    def _expired(self) -> list[Simulator]:
        """Drops the episodes whose lease ran out (under self._lock); returns them to close."""
        now = self._clock()
        gone = [eid for eid, live in self._episodes.items() if live.expires <= now]
        return [self._episodes.pop(eid).sim for eid in gone]

    def _admit(self) -> list[Simulator]:
        """Makes room for one more episode or raises AtCapacity (under self._lock)."""
        expired = self._expired() if len(self._episodes) >= self.max_episodes else []
        if len(self._episodes) >= self.max_episodes:
            wait = min(live.expires for live in self._episodes.values()) - self._clock()
            for sim in expired:
                sim.close()
            raise AtCapacity(f"all {self.max_episodes} episode slots are held by live episodes",
                             detail={"max_episodes": self.max_episodes, "lease_s": self.lease_s},
                             retry_after=math.ceil(max(wait, 1.0)))
        return expired

    def backends(self) -> BackendListResponse:
        """Every registered backend, installed here or not, and the one this service runs."""
        return BackendListResponse(backends=SIMULATORS.status(), active=self.backend)

    def reset(self, request: ResetRequest) -> ResetResponse:
        with self._lock:
            expired = self._admit()
        for old in expired:
            old.close()
        episode_id = uuid.uuid4().hex
        sim = self._factory(episode_id)
        obs = sim.reset(seed=request.seed, options=request)  # raises before anything is stored
        with self._lock:
            try:
                expired = self._admit()  # a concurrent reset may have taken the slot meanwhile
            except AtCapacity:
                sim.close()
                raise
            self._episodes[episode_id] = _Live(sim, self._clock() + self.lease_s)
        for old in expired:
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
            live = self._episodes.pop(episode_id, None)
        if live is None:
            raise EpisodeNotFound(f"no live episode {episode_id!r}", detail={"episode_id": episode_id})
        live.sim.close()

    @property
    def live(self) -> int:
        with self._lock:
            return sum(1 for live in self._episodes.values() if live.expires > self._clock())

    def trajectories(self, split: str) -> TrajectoryListResponse:
        return TrajectoryListResponse(split=split, ids=sorted(load_split(split, self.trajectories_dir)))

    async def ready(self) -> None:
        load_split("valid_seen", self.trajectories_dir)
