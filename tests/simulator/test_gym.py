"""The Gymnasium envs over the simulator (robogpt_simulator.gym): registration, Gymnasium's own
checker, an expert replay to success through env.step, ALFRED's truncation, mask targets, text."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from robogpt_shared.alfred import find_trajectory
from robogpt_shared.kit.errors import ServiceError, Unavailable

import robogpt_simulator.gym  # noqa: F401 - registers the ids
from robogpt_simulator.gym import commands

EGG = "valid_seen/pick_and_place_simple-Egg-None-Microwave-4/trial_T20190906_234406_356490"
ENV, TEXT = "RoboGPT/ALFRED-v0", "RoboGPT/ALFRED-Text-v0"


def expert(traj_id: str) -> list[tuple[str, str | None]]:
    """(action, target object id) of each expert low action (PutObject's target: the receptacle)."""
    out = []
    for low in find_trajectory(traj_id)["plan"]["low_actions"]:
        api = low["api_action"]
        oid = api.get("receptacleObjectId") if api["action"] == "PutObject" else api.get("objectId")
        out.append((api["action"], oid))
    return out


def test_plain_gymnasium_makes_the_env_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium as g\n"
        "assert 'robogpt_simulator' not in sys.modules\n"
        f"e = g.make('robogpt_simulator.gym:{ENV}', trajectory={EGG!r}, frame_size=64, render_mode='rgb_array')\n"
        "obs, info = e.reset(seed=0)\n"
        "assert obs['rgb'].shape == (64, 64, 3) and e.render().shape == (64, 64, 3)\n"
        f"assert g.make('{TEXT}', trajectory={EGG!r}).reset(seed=0)[0].startswith('Your task is to:')\n"
        "print('made', info['goal'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "made Put an egg in the microwave." in out.stdout


@pytest.mark.parametrize("target", ["index", "mask"])
def test_check_env_passes(target):
    env = gymnasium.make(ENV, trajectory=EGG, frame_size=48, target=target, render_mode="rgb_array")
    check_env(env.unwrapped)  # render checks included: rgb_array is the one render mode
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert obs["depth"].dtype == np.float32 and obs["depth"].max() > 0
    assert set(np.unique(obs["segmentation"])) <= set(info["objects"]) | {0}
    env.close()


def test_check_env_passes_for_the_text_variant():
    env = gymnasium.make(TEXT, split="valid_seen", frame_size=48)
    check_env(env.unwrapped)  # also builds the "ansi" and "rgb_array" variants from the spec
    text, info = env.reset(seed=5)
    assert env.observation_space.contains(text) and info["trajectory_id"].startswith("valid_seen/")
    assert env.reset(seed=5)[1]["trajectory_id"] == info["trajectory_id"]  # the split is drawn from the seed


def test_expert_replay_through_step_succeeds_with_reward_one():
    env = gymnasium.make(ENV, trajectory=EGG, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    assert info["goal_conditions_at_reset"] == 0
    total, actions = 0.0, env.unwrapped.ACTIONS
    for name, oid in expert(EGG):
        target = env.unwrapped.index_of(oid) if oid else 0
        obs, reward, terminated, truncated, info = env.step({"action": actions.index(name), "target": target})
        assert info["action_success"], (name, info["error"])
        assert not (terminated or truncated)
        total += reward
    obs, reward, terminated, truncated, info = env.step({"action": actions.index("Stop"), "target": 0})
    total += reward
    assert terminated and not truncated and info["success"]
    assert total == pytest.approx(1.0)
    assert info["goal_conditions_satisfied"] == info["goal_conditions_total"]
    assert np.array_equal(env.render(), obs["rgb"])


def test_truncated_after_max_failures_failed_actions():
    env = gymnasium.make(ENV, trajectory=EGG, frame_size=48, max_failures=3)
    env.reset(seed=0)
    pickup = env.unwrapped.ACTIONS.index("PickupObject")
    microwave = next(i for i, (_, t) in env.unwrapped.session.table.items() if t == "Microwave")
    errors = []
    for n, target in enumerate([0, 250, microwave], start=1):  # no object, past the table, not visible
        obs, reward, terminated, truncated, info = env.step({"action": pickup, "target": target})
        assert not info["action_success"] and info["failures"] == n and info["steps"] == n and reward == 0.0
        assert truncated == (n == 3) and not terminated
        errors.append(info["error"])
    assert errors[:2] == ["target 0 names no object of this episode", "target 250 names no object of this episode"]
    assert "is not pickupable" in errors[2] or "not visible" in errors[2]
    with pytest.raises(ServiceError):  # the simulator's EpisodeOver: reset to go on
        env.step({"action": 0, "target": 0})


def test_a_mask_target_selects_the_object_it_covers():
    env = gymnasium.make(ENV, trajectory=EGG, target="mask")
    env.reset(seed=0)
    actions, plan = env.unwrapped.ACTIONS, expert(EGG)
    blank = np.zeros((300, 300), np.uint8)
    for name, _ in plan[:6]:  # the expert's moves to the sink, before it picks up the egg
        obs, *_ = env.step({"action": actions.index(name), "target": blank})
    # the egg is in the sink, out of the frame's pixels (docs/simulator.md, Known limits); the apple beside it shows
    table = env.unwrapped.session.table
    seg = obs["segmentation"]
    apple = next(i for i, (_, t) in table.items() if t == "Apple" and (seg == i).sum() > 50)
    # a mask over another object selects that one (which cannot be picked up) ...
    counter = next(i for i, (_, t) in table.items() if t == "CounterTop" and (seg == i).sum() > 1000)
    pickup = actions.index("PickupObject")
    obs, _, _, _, info = env.step({"action": pickup, "target": (seg == counter).astype(np.uint8)})
    assert not info["action_success"] and table[counter][0] in info["error"] and info["held_object"] is None
    # ... and the apple's pixels, grown by a margin of what is around them, the apple
    ys, xs = np.nonzero(obs["segmentation"] == apple)
    box = blank.copy()
    box[max(ys.min() - 2, 0):ys.max() + 3, max(xs.min() - 2, 0):xs.max() + 3] = 1
    _, _, _, _, info = env.step({"action": pickup, "target": box})
    assert info["action_success"] and info["held_object"] == table[apple][0] and info["held_index"] == apple
    # an empty mask names nothing: a failed action, counted
    _, _, _, _, info = env.step({"action": actions.index("OpenObject"), "target": blank})
    assert not info["action_success"] and info["error"] == "the mask selects no pixel" and info["failures"] == 2


def test_text_env_replays_the_expert_as_commands():
    env = gymnasium.make(TEXT, trajectory=EGG, render_mode="ansi")
    text, info = env.reset(seed=0)
    assert text.startswith("Your task is to: Put an egg in the microwave.")
    verbs = {"MoveAhead": "go forward", "RotateLeft": "turn left", "RotateRight": "turn right",
             "LookUp": "look up", "LookDown": "look down", "PickupObject": "pick up", "PutObject": "put in",
             "OpenObject": "open", "CloseObject": "close the"}
    total = 0.0
    for name, oid in expert(EGG):
        command = verbs[name]
        if oid:
            target = info["names"][env.unwrapped.index_of(oid)]
            command = f"{command} {target.split()[0] if name == 'CloseObject' else target}"
            assert command in info["admissible_commands"] or name in ("PutObject", "CloseObject")
        text, reward, terminated, truncated, info = env.step(command)
        assert info["action_success"], (command, text)
        total += reward
    assert "You are holding nothing." in text and "microwave 1 (closed" in text
    text, reward, terminated, truncated, info = env.step("stop")
    assert terminated and info["success"] and total + reward == pytest.approx(1.0)
    assert "The task is done." in text and env.render() == text


def test_text_env_counts_what_it_cannot_do():
    env = gymnasium.make(TEXT, trajectory=EGG, max_failures=2)
    env.reset(seed=0)
    text, _, _, truncated, info = env.step("juggle the apples")
    assert "Nothing happens: 'juggle the apples' is not a command I know." in text and not truncated
    text, _, _, truncated, info = env.step("open the fridge")  # there is none: no such object
    assert "Nothing happens" in text and truncated and info["failures"] == 2


def test_grammar():
    assert commands.parse("Go forward.") == commands.Command("MoveAhead")
    assert commands.parse("pick up Mug|1|2|3") == commands.Command("PickupObject", "mug|1|2|3")
    assert commands.parse("take mug 1 from countertop 2") == commands.Command("PickupObject", "mug 1")
    put = commands.Command("PutObject", "coffeemachine 1", "mug 1")
    assert commands.parse("put mug 1 in/on coffeemachine 1") == put
    assert commands.parse("put in the fridge") == commands.Command("PutObject", "the fridge", None)
    assert commands.parse("move mug 1 to sinkbasin 1") == commands.Command("PutObject", "sinkbasin 1", "mug 1")
    assert commands.parse("turn on desk lamp") == commands.Command("ToggleObjectOn", "desk lamp")
    assert commands.parse("turn left") == commands.Command("RotateLeft")
    assert commands.parse("fly away") is None
    table = {1: ("Fridge|1", "Fridge"), 2: ("Mug|a", "Mug"), 3: ("Mug|b", "Mug"), 4: ("DeskLamp|c", "DeskLamp")}
    assert commands.names(table) == {1: "fridge 1", 2: "mug 1", 3: "mug 2", 4: "desklamp 1"}
    assert commands.resolve("the fridge", table, {}) == 1
    assert commands.resolve("mug 2", table, {}) == 3
    assert commands.resolve("mug", table, {"Mug|a": 2.0, "Mug|b": 0.5}) == 3  # the nearest visible one
    assert commands.resolve("desk lamp", table, {}) == 4 and commands.resolve("mug|a", table, {}) == 2
    assert commands.resolve("mug 3", table, {}) is None and commands.resolve("toaster", table, {}) is None


@pytest.mark.skipif(importlib.util.find_spec("ai2thor") is not None, reason="AI2-THOR is installed here")
def test_ai2thor_backend_without_ai2thor_is_a_clear_error():
    with pytest.raises(Unavailable, match="not installed: ai2thor"):
        gymnasium.make(ENV, trajectory=EGG, backend="ai2thor")
    with pytest.raises(ValueError, match="exactly one of"):
        gymnasium.make(ENV)
