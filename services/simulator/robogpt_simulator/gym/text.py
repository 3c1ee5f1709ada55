"""`RoboGPT/ALFRED-Text-v0`: the same ALFRED episode for text agents (ALFWorld-style LLM agents).

    env = gymnasium.make("robogpt_simulator.gym:RoboGPT/ALFRED-Text-v0", trajectory="valid_seen/<task>/<trial>")
    text, info = env.reset(seed=0)
    text, reward, terminated, truncated, info = env.step("open the fridge")

Observation: `Text` (the task, what the last command did, the heading, the held object, the visible
objects with their states); action: `Text`, a command of robogpt_simulator.gym.commands' grammar.
`info` is the image env's (robogpt_simulator.gym.env) plus `admissible_commands` (what this view
affords) and `names` ({index: "mug 1"}). A command outside the grammar, or naming no object of the
episode, is a failed action ("Nothing happens: ..."), counted like any other. Reward, terminated and
truncated: robogpt_simulator.gym.base. Frames are rendered only for render_mode="rgb_array";
render_mode="ansi" returns the last text observation.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from gymnasium import spaces
from robogpt_shared.contracts.simulator import NAV_ACTIONS, Action, StepResult

from robogpt_simulator.gym import commands
from robogpt_simulator.gym.base import AlfredBase

MAX_OBSERVATION = 8192
_ID = re.compile(r"[A-Za-z]+\|[^\s,()]+")
MAX_COMMAND = 256


class AlfredTextEnv(AlfredBase):
    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, trajectory: str | dict[str, Any] | None = None, *, split: str | None = None,
                 backend: str = "builtin", frame_size: int = 300, max_steps: int = 1000, max_failures: int = 10,
                 max_objects: int = 256, render_mode: str | None = None, trajectories_dir: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}")
        super().__init__(trajectory, split=split, backend=backend, frame_size=frame_size, max_steps=max_steps,
                         max_failures=max_failures, max_objects=max_objects, render=render_mode == "rgb_array",
                         trajectories_dir=trajectories_dir)
        self.render_mode = render_mode
        self.observation_space = spaces.Text(MAX_OBSERVATION, charset=commands.CHARSET)
        self.action_space = spaces.Text(MAX_COMMAND, charset=commands.CHARSET)
        self._text = ""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._begin(seed, options)
        self._text = self._describe("You are in the middle of a room.")
        return self._text, self._info()

    def step(self, action: str):
        result, feedback = self._act(str(action))
        reward, terminated, truncated, info = self._outcome(result)
        if terminated:
            feedback += " The task is done." if result.goal.success else " The task is not done."
        elif truncated:
            over = (f"{result.failures} failed actions" if result.failures >= self.session.max_failures
                    else f"{result.steps} steps")
            feedback += f" The episode is over: {over}."
        self._text = self._describe(feedback)
        return self._text, reward, terminated, truncated, info

    def _act(self, text: str) -> tuple[StepResult, str]:
        session = self.session
        command = commands.parse(text)
        if command is None:
            return self._failed("PickupObject", f"{commands.clean(text)[:60]!r} is not a command I know")
        if command.action in NAV_ACTIONS or command.action == "Stop":
            result = session.step(Action(action=command.action))
            return result, self._feedback(result, command.action)
        visible = {o.object_id: o.distance for o in session.observation.visible_objects}
        index = commands.resolve(command.target, session.table, visible)
        if index is None:
            return self._failed(command.action, f"there is no {commands.clean(command.target)[:60]} here")
        oid = session.table[index][0]
        if command.action == "PutObject":
            named = None
            if command.held is not None:
                held_index = commands.resolve(command.held, session.table, visible)
                if held_index is None:
                    return self._failed(command.action, f"there is no {commands.clean(command.held)[:60]} here")
                named = session.table[held_index][0]
            held = session.observation.held_object
            result = session.step(Action(action="PutObject", object_id=named, receptacle_object_id=oid))
            return result, self._feedback(result, "PutObject", oid, held)
        result = session.step(Action(action=command.action, object_id=oid))
        return result, self._feedback(result, command.action, oid)

    def _failed(self, action: str, why: str) -> tuple[StepResult, str]:
        result = self.session.null_step(action, why)
        return result, f"Nothing happens: {why.rstrip('.')}."

    def _feedback(self, result: StepResult, action: str, target: str | None = None, held: str | None = None) -> str:
        name_of = self._names_by_id()
        if not result.action_success:
            why = result.error_message
            for oid in sorted(set(_ID.findall(why)), key=len, reverse=True):  # ids as the names the agent uses
                why = why.replace(oid, name_of.get(oid, oid))
            return f"Nothing happens: {why.rstrip('.')}."
        return commands.done_text(action, name_of.get(target, "it"), name_of.get(held, "it"))

    def _names_by_id(self) -> dict[str, str]:
        table = self.session.table
        return {table[i][0]: name for i, name in commands.names(table).items()}

    def _describe(self, feedback: str) -> str:
        return commands.describe(self.session.observation, self.session.goal_text, feedback, self._names_by_id(),
                                 MAX_OBSERVATION)

    def _info(self) -> dict[str, Any]:
        info = super()._info()
        info["names"] = commands.names(self.session.table)
        info["admissible_commands"] = commands.admissible(self.session.observation, self._names_by_id())
        return info

    def render(self) -> str | np.ndarray | None:
        """"ansi": the last text observation; "rgb_array": the last RGB frame; None otherwise."""
        if self.render_mode == "ansi":
            return self._text
        if self.render_mode == "rgb_array" and self.session.observation is not None:
            return self.session.frames().rgb
        return None
