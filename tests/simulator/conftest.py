"""Helpers for the simulator tests: small hand-built ALFRED traj_data dicts on real floor plans."""

from __future__ import annotations

from typing import Any

import pytest
from robogpt_simulator.backends.builtin import BuiltinSimulator


def make_traj(*, floor_plan: str = "FloorPlan1", poses: list[tuple[str, tuple[float, float, float]]] = (),
              agent: tuple[float, float, int, int] = (-1.0, 1.0, 270, 0), task_type: str = "pick_and_place_simple",
              params: dict[str, Any] | None = None, low_actions: list[dict] | None = None) -> dict[str, Any]:
    x, z, rot, hor = agent
    return {
        "task_type": task_type,
        "task_id": "trial_test",
        "pddl_params": {"object_target": "Apple", "parent_target": "Fridge", "mrecep_target": "",
                        "toggle_target": "", "object_sliced": False, **(params or {})},
        "scene": {
            "floor_plan": floor_plan,
            "init_action": {"action": "TeleportFull", "x": x, "y": 0.9010459, "z": z, "rotation": rot, "horizon": hor},
            "object_poses": [{"objectName": f"{t}_abc123", "position": {"x": p[0], "y": p[1], "z": p[2]},
                              "rotation": {"x": 0, "y": 0, "z": 0}} for t, p in poses],
            "object_toggles": [],
            "dirty_and_empty": False,
        },
        "plan": {"low_actions": [{"api_action": a, "high_idx": 0} for a in (low_actions or [])], "high_pddl": []},
        "turk_annotations": {"anns": [{"task_desc": "test task"}]},
    }


@pytest.fixture
def sim() -> BuiltinSimulator:
    return BuiltinSimulator(render=False)
