"""Unseen floor plans: a world from the floor plan's layouts and the task's own file alone, and the
leave-floor-plans-out protocol (nothing mined from trajectories has seen the held-out floor plans).

The full figures print with
    .venv/bin/robogpt sim replay data/alfred_traj/unseen_dev.jsonl.zst data/alfred_traj/unseen_test.jsonl.zst
"""

import copy
import json
import math
import re

import pytest
from robogpt_orchestrator.agent.priors import PRIORS_PATH
from robogpt_perception.learned.data import is_held_out
from robogpt_simulator import scene
from robogpt_shared.alfred import load_split
from robogpt_simulator.episode import episode_from_traj
from robogpt_simulator.replay import replay, summarise

HELD_OUT = scene.HELD_OUT
ROOMS = {"kitchen": range(1, 31), "living room": range(201, 231), "bedroom": range(301, 331),
         "bathroom": range(401, 431)}
UNSEEN_ALFRED = {10, 219, 308, 424, 9, 29, 215, 226, 315, 325, 404, 425}  # valid_unseen, tests_unseen


def _number(plan: str) -> int:
    return int(plan[len("FloorPlan"):])


@pytest.fixture
def no_catalog(monkeypatch):
    """The simulator as it is on a floor plan nothing was mined from: an empty scene catalog."""
    empty = {**scene.catalog(), "statics": {}, "extra_cells": {}}
    monkeypatch.setattr(scene, "catalog", lambda: empty)
    scene.load_floor_plan.cache_clear()
    yield
    scene.load_floor_plan.cache_clear()


def _lamp_task():
    rows = load_split("unseen_dev")
    return next(t for t in rows.values() if t["task_type"] == "look_at_obj_in_light")


# ---- the protocol --------------------------------------------------------------------------------------
def test_held_out_floor_plans_are_two_train_floor_plans_of_each_room_type():
    dev, test = (set(scene.HELD_OUT_FLOOR_PLANS[s]) for s in ("unseen_dev", "unseen_test"))
    assert not dev & test
    for plans in (dev, test):
        assert sorted(next(r for r, nums in ROOMS.items() if _number(p) in nums) for p in plans) == \
            sorted(ROOMS), plans
    assert not {_number(p) for p in HELD_OUT} & UNSEEN_ALFRED  # ALFRED's own unseen plans have no train data
    assert all(is_held_out(p) for p in HELD_OUT)  # the learned perception never trained on their frames


@pytest.mark.parametrize("split", ["unseen_dev", "unseen_test"])
def test_unseen_splits_hold_every_trajectory_of_their_floor_plans_and_no_other(split):
    rows = load_split(split)
    plans = {t["scene"]["floor_plan"] for t in rows.values()}
    assert plans == set(scene.HELD_OUT_FLOOR_PLANS[split])
    assert all(key.startswith(f"{split}/") for key in rows)
    assert len(rows) >= 200


def test_no_artefact_mined_from_trajectories_knows_a_held_out_floor_plan():
    catalog = scene.catalog()
    assert not HELD_OUT & set(catalog["floor_plans"])
    assert not HELD_OUT & set(catalog["statics"]) and not HELD_OUT & set(catalog["extra_cells"])
    priors = json.loads(PRIORS_PATH.read_text())
    assert priors["floor_plans"] and not HELD_OUT & set(priors["floor_plans"])
    # and no held-out trajectory's fixed-object id or walked cell was mined under another floor plan's name
    mined_ids = {oid for ids in catalog["statics"].values() for oid in ids}
    for split in scene.HELD_OUT_FLOOR_PLANS:
        for traj in load_split(split).values():
            plan = scene.load_floor_plan(traj["scene"]["floor_plan"])
            movables = [(o["objectName"].split("_")[0], tuple(o["position"][k] for k in "xyz"))
                        for o in traj["scene"]["object_poses"]]
            named = scene.named_statics(traj["plan"]["low_actions"], {f.object_id for f in plan.fixed}, movables)
            assert named or traj["task_type"] != "look_at_obj_in_light"  # the lamp, at least
            assert not set(named) & mined_ids, traj["id"]


def test_the_catalog_and_the_priors_record_what_they_were_mined_from():
    catalog = scene.catalog()
    assert catalog["trajectories"] > 5000
    assert set(catalog["statics"]) <= set(catalog["floor_plans"])
    for name in catalog["floor_plans"]:
        assert re.fullmatch(r"FloorPlan\d+", name) and name in scene.floor_plan_names()


# ---- the world from the floor plan and the task alone --------------------------------------------------
def test_a_floor_plan_the_catalog_does_not_know_gets_the_lamp_its_task_names(no_catalog):
    traj = _lamp_task()
    lamp_ids = {a["api_action"]["objectId"] for a in traj["plan"]["low_actions"]
                if a["api_action"]["action"] == "ToggleObjectOn"}
    world = episode_from_traj(traj).world
    lamps = [world.resolve(oid) for oid in lamp_ids]
    assert lamps and all(o is not None and o.fixed and o.toggleable for o in lamps)
    assert replay(traj).success


def test_the_lamp_and_the_faucet_come_from_the_task_file_only(no_catalog):
    traj = copy.deepcopy(_lamp_task())
    plan = scene.load_floor_plan(traj["scene"]["floor_plan"])
    assert not any(f.object_type in ("DeskLamp", "FloorLamp", "Faucet") for f in plan.fixed)
    low = traj["plan"]["low_actions"]
    lamp = next(a["api_action"]["objectId"] for a in low if a["api_action"]["action"] == "ToggleObjectOn")
    faucet = "Faucet|-01.11|+00.91|+01.23"
    low.append({"api_action": {"action": "ToggleObjectOn", "objectId": faucet}, "high_idx": 9})
    world = episode_from_traj(traj).world
    assert world.resolve(faucet).object_type == "Faucet" and world.resolve(lamp) is not None
    # without the actions that name them, they are not there: nothing else supplies them
    traj["plan"]["low_actions"] = [a for a in low if a["api_action"].get("objectId") not in (lamp, faucet)]
    world = episode_from_traj(traj).world
    assert world.resolve(faucet) is None and world.resolve(lamp) is None


def test_the_cells_the_expert_walks_on_are_reachable_without_the_catalog(no_catalog):
    rows = load_split("unseen_test")
    walked_off_layout = 0
    for traj in list(rows.values())[::10]:
        init = traj["scene"]["init_action"]
        cells = scene.walked_cells(init["x"], init["z"], init["rotation"], traj["plan"]["low_actions"])
        world = episode_from_traj(traj).world
        walked_off_layout += len(cells - world.floor_plan.reachable)
        assert all(world.is_reachable(i * scene.GRID, j * scene.GRID) for i, j in cells), traj["id"]
    assert walked_off_layout > 0  # layout.npy alone would have blocked the expert


def test_a_task_that_names_nothing_new_gets_the_floor_plans_world():
    traj = copy.deepcopy(next(iter(load_split("valid_seen").values())))
    traj["plan"]["low_actions"] = []
    world = episode_from_traj(traj).world
    plan = scene.load_floor_plan(traj["scene"]["floor_plan"])
    assert sorted(o.object_id for o in world.live() if o.fixed) == sorted(f.object_id for f in plan.fixed)
    start = traj["scene"]["init_action"]
    assert world.extra_cells == {(round(start["x"] / 0.25), round(start["z"] / 0.25))}


@pytest.mark.parametrize("split", ["unseen_dev", "unseen_test"])
def test_unseen_expert_replays_reach_the_goal(split):
    rows = load_split(split)
    summary = summarise([replay(t, n) for n, t in list(rows.items())[::3]])  # every 3rd; the full run in the CLI
    assert summary["success"] / summary["total"] >= 0.95, summary


def test_valid_seen_replays_the_same_with_no_catalog_at_all(no_catalog):
    rows = load_split("valid_seen")
    summary = summarise([replay(t, n) for n, t in list(rows.items())[::3]])
    assert summary["success"] / summary["total"] >= 0.95, summary


def test_a_task_file_naming_things_outside_any_house_gets_no_such_object_and_bad_poses_are_refused():
    from robogpt_shared.contracts.simulator import CorruptTrajectory, ResetRequest
    from robogpt_simulator.backends.builtin import BuiltinSimulator

    traj = copy.deepcopy(next(iter(load_split("valid_seen").values())))
    low = traj["plan"]["low_actions"]
    for oid in ("DeskLamp|nan|inf|-01.00", "DeskLamp|1e308|+00.90|-01.00", "Zzz|+01.00|+00.90|-01.00"):
        low.append({"api_action": {"action": "ToggleObjectOn", "objectId": oid}})
    world = episode_from_traj(traj).world
    assert all(math.isfinite(v) and abs(v) <= scene.MAX_COORD for o in world.live() for v in o.position)
    sim = BuiltinSimulator(render=True)
    sim.reset(options=ResetRequest(traj_data=traj, render=True))  # renders: every box is finite
    for where, field in (("object_poses", "x"), ("init_action", "z")):
        bad = copy.deepcopy(traj)
        target = bad["scene"]["object_poses"][0]["position"] if where == "object_poses" else bad["scene"]["init_action"]
        target[field] = float("nan") if where == "object_poses" else 1e300
        with pytest.raises(CorruptTrajectory):
            episode_from_traj(bad)
