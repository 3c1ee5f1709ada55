"""Gymnasium environments over the RoboGPT simulator (the `gym` extra: `pip install robogpt-simulator[gym]`).

    RoboGPT/ALFRED-v0       RGB / depth / instance segmentation / pose in, ALFRED's 13 actions with
                            a target (object index or mask) out (robogpt_simulator.gym.env)
    RoboGPT/ALFRED-Text-v0  the same episode as text observations and text commands, for
                            ALFWorld-style LLM agents (robogpt_simulator.gym.text)

Importing this module registers both ids. Gymnasium 1.x finds them with nothing imported first
through its "module:id" form, `gymnasium.make("robogpt_simulator.gym:RoboGPT/ALFRED-v0", ...)`;
after `import robogpt_simulator.gym` the bare id works too. (Gymnasium 1.x dropped the plugin
entry points that 0.26-0.29 loaded on `import gymnasium`, so none is declared.)
"""

from __future__ import annotations

import gymnasium

ALFRED_ID = "RoboGPT/ALFRED-v0"
ALFRED_TEXT_ID = "RoboGPT/ALFRED-Text-v0"
ENTRY_POINTS = {ALFRED_ID: "robogpt_simulator.gym.env:AlfredEnv",
                ALFRED_TEXT_ID: "robogpt_simulator.gym.text:AlfredTextEnv"}


def register_envs() -> None:
    """Registers both ids (once; a second call changes nothing)."""
    for env_id, entry_point in ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            # the simulator owns the step limit (ALFRED's rules), so no TimeLimit wrapper
            gymnasium.register(id=env_id, entry_point=entry_point)


register_envs()

__all__ = ["ALFRED_ID", "ALFRED_TEXT_ID", "register_envs"]
