"""Fidelity on real data: ALFRED's expert demonstrations replayed under the simulator's rules.

The full figures (valid_seen and the 500-trajectory train sample) print with
    .venv/bin/robogpt sim replay data/alfred_traj/valid_seen.jsonl.zst data/alfred_traj/train_sample500.jsonl.zst
"""

import copy

from robogpt_shared.alfred import load_split
from robogpt_simulator.replay import replay, summarise


def test_valid_seen_expert_replays_reach_the_goal():
    rows = load_split("valid_seen")
    assert len(rows) == 251
    results = [replay(traj, name) for name, traj in rows.items()]
    summary = summarise(results)
    assert summary["success"] / summary["total"] >= 0.95, summary


def test_train_sample_subset_replays():
    rows = load_split("train_sample500")
    assert len(rows) == 500
    subset = list(rows.items())[::5]  # every 5th: 100 trajectories keep the tier fast; full run in the CLI
    summary = summarise([replay(t, n) for n, t in subset])
    assert summary["success"] / summary["total"] >= 0.90, summary


def _first_with(rows, action):
    return next(t for t in rows.values() if any(a["api_action"]["action"] == action for a in t["plan"]["low_actions"]))


def test_rules_are_checked_skipping_an_open_breaks_the_replay():
    traj = copy.deepcopy(_first_with(load_split("valid_seen"), "OpenObject"))
    assert replay(traj).success
    low = traj["plan"]["low_actions"]
    i = next(k for k, a in enumerate(low) if a["api_action"]["action"] == "OpenObject")
    del low[i]
    result = replay(traj)
    assert not result.success and result.cause is not None and result.failures >= 1


def test_rules_are_checked_dropping_moves_puts_objects_out_of_reach():
    traj = copy.deepcopy(_first_with(load_split("valid_seen"), "PickupObject"))
    traj["plan"]["low_actions"] = [a for a in traj["plan"]["low_actions"] if a["api_action"]["action"] != "MoveAhead"]
    result = replay(traj)
    assert not result.success and result.failures >= 1


def test_goal_not_met_without_the_actions():
    traj = copy.deepcopy(next(iter(load_split("valid_seen").values())))
    traj["plan"]["low_actions"] = []
    result = replay(traj)
    assert not result.success and result.cause == "goal_not_met" and result.goal_condition_fraction < 1.0
