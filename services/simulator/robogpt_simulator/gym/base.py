"""What the image and the text env share: choosing the episode, the reset seed, reward and info.

Episode source: `trajectory` (a shipped id such as `valid_seen/<task>/<trial>`, or a traj_data
dict), or `split` (a shipped split: each reset draws one of its trajectories with the env's
`np_random`, so `reset(seed=s)` always picks the same one); `reset(options={"trajectory": ...})`
overrides either for one episode. The simulator's own reset seed is drawn from `np_random` too.

Reward: goal-condition progress, `satisfied / total` now minus the same fraction before the step
(an episode's rewards sum to its final fraction minus the fraction at reset; 1.0 for a solved task
that starts with no condition met). `terminated` (the agent said Stop) and `truncated` (`max_steps`
steps or `max_failures` failed actions, ALFRED's 1000 and 10 at most) are the simulator's.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from robogpt_shared.alfred import SPLITS, load_split
from robogpt_shared.contracts.simulator import StepResult

from robogpt_simulator.gym.session import Session


class AlfredBase(gym.Env):
    def __init__(self, trajectory: str | dict[str, Any] | None = None, *, split: str | None = None,
                 backend: str = "builtin", frame_size: int = 300, max_steps: int = 1000, max_failures: int = 10,
                 max_objects: int = 256, render: bool = True, trajectories_dir: str | None = None) -> None:
        if (trajectory is None) == (split is None):
            raise ValueError("give exactly one of trajectory= (a shipped id or a traj_data dict) or split=")
        if split is not None and split not in SPLITS:
            raise ValueError(f"unknown split {split!r}; shipped: {', '.join(SPLITS)}")
        if trajectory is not None and not isinstance(trajectory, (str, dict)):
            raise TypeError("trajectory= is a shipped trajectory id (str) or a traj_data dict")
        self.trajectory, self.split = trajectory, split
        self.backend, self.frame_size, self.max_objects = backend, frame_size, max_objects
        self.session = Session(backend=backend, trajectories_dir=trajectories_dir, frame_size=frame_size,
                               max_steps=max_steps, max_failures=max_failures, render=render, max_objects=max_objects)
        self.trajectory_id: str | None = None  # the current episode's shipped id (None for a traj_data dict)

    # ---- the episode ------------------------------------------------------------------------
    def _source(self, options: dict[str, Any] | None) -> dict[str, Any]:
        chosen = (options or {}).get("trajectory", self.trajectory)
        if chosen is None:
            ids = sorted(load_split(self.split, self.session.trajectories_dir))
            chosen = ids[int(self.np_random.integers(len(ids)))]
        self.trajectory_id = chosen if isinstance(chosen, str) else None
        return {"trajectory_id": chosen} if isinstance(chosen, str) else {"traj_data": chosen}

    def _begin(self, seed: int | None, options: dict[str, Any] | None) -> None:
        super().reset(seed=seed)
        source = self._source(options)
        self.session.reset(source, seed=int(self.np_random.integers(2**32)))
        self._fraction = self.session.status.goal_condition_fraction

    def _outcome(self, result: StepResult) -> tuple[float, bool, bool, dict[str, Any]]:
        fraction = result.goal.goal_condition_fraction
        reward, self._fraction = float(fraction - self._fraction), fraction
        return reward, result.terminated, result.truncated, self._info()

    def _info(self) -> dict[str, Any]:
        return {**self.session.info(), "trajectory_id": self.trajectory_id}

    def index_of(self, object_id: str) -> int:
        """The instance index of `object_id` in the current episode (0: no such object)."""
        return self.session.index.get(object_id, 0)

    def close(self) -> None:
        self.session.close()
