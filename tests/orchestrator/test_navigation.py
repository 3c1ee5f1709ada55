"""Lattice path planning on a map's obstacle channel, and the evaluation table's bookkeeping."""

from __future__ import annotations

import json

import numpy as np

from robogpt_shared.geometry import Pose
from robogpt_orchestrator.agent.navigation import MapView, Navigator, horizon_for
from robogpt_cli.evaluation import done_keys, table
from robogpt_orchestrator.report import markdown


def view_with_wall() -> MapView:
    """A 4 m x 4 m room (walls on its border) with a wall across x = 0 from z = -2 to z = 0.5."""
    size, res = 80, 0.05
    grid = np.zeros((3, size, size), np.uint8)
    grid[0, 0, :] = grid[0, -1, :] = grid[0, :, 0] = grid[0, :, -1] = 1
    col = size // 2  # x = 0
    grid[0, : size // 2 + 10, col] = 1  # z from -2 to 0.5
    grid[1] = 1
    grid[2, 5, 60] = 1  # a Mug at x = 1.0, z = -1.75
    return MapView({"obstacle": 0, "explored": 1, "Mug": 2}, grid, res, size, (0.0, 0.0))


def walk(nav: Navigator, pose: Pose, actions: list[str]) -> tuple[int, int]:
    i, j, h = round(pose.x / 0.25), round(pose.z / 0.25), round(pose.rotation / 90) % 4
    for a in actions:
        if a == "MoveAhead":
            di, dj = ((0, 1), (1, 0), (0, -1), (-1, 0))[h]
            i, j = i + di, j + dj
            assert nav.free((i, j)), "the path runs through a blocked point"
        else:
            h = (h + (1 if a == "RotateRight" else -1)) % 4
    return i, j


def test_the_path_goes_around_the_wall_to_a_pose_that_sees_the_target():
    view = view_with_wall()
    nav = Navigator(wall_margin=0.3)
    start = Pose(x=-1.0, z=-1.0, rotation=0, horizon=30)
    nav.update(view, start)
    assert not nav.free((0, -4)) and nav.free((-4, -4))
    target = view.points("Mug")
    path = nav.plan(start, nav.sees(target, reach=0.9))
    assert path is not None
    i, j = walk(nav, start, path)
    assert i > 0 and np.hypot(i * 0.25 - target[0, 0], j * 0.25 - target[0, 1]) <= 0.9 + 1e-6
    assert path.count("MoveAhead") >= 8  # around the wall's end at z = 0.5, not through it


def test_a_bump_blocks_the_point_and_known_ground_stays_free():
    view = view_with_wall()
    nav = Navigator(wall_margin=0.3)
    start = Pose(x=-1.0, z=-1.0, rotation=0, horizon=30)
    nav.update(view, start)
    nav.bumped.add((-4, -3))
    assert not nav.free((-4, -3))
    nav.traversed.add((0, -4))
    assert nav.free((0, -4))


def test_horizon_looks_down_at_low_things_and_level_at_eye_height():
    pose = Pose(x=0, z=0, rotation=0, horizon=30)
    assert horizon_for(pose, (0.0, 0.0, 0.5)) == 60
    assert horizon_for(pose, (0.0, 1.5, 2.0)) == 0


def test_the_table_aggregates_results_and_resume_skips_done_items(tmp_path):
    results = tmp_path / "results.jsonl"
    rows = [
        {"key": "a", "ablation": "full", "replans": 1, "metrics": {"success": True, "goal_conditions_met": 2,
         "goal_conditions_total": 2, "steps": 20, "expert_steps": 10, "hlp_correct": True}},
        {"key": "b", "ablation": "full", "replans": 0, "metrics": None},
        {"key": "a", "ablation": "no-replan", "replans": 0, "metrics": {"success": False, "goal_conditions_met": 1,
         "goal_conditions_total": 2, "steps": 40, "expert_steps": 10, "hlp_correct": False}},
    ]
    results.write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert done_keys(rows) == {("full", "a"), ("full", "b"), ("no-replan", "a")}
    summary = table(results, ["full", "no-replan"])
    assert summary["full"]["n"] == 2 and summary["full"]["sr"] == 0.5 and summary["full"]["replans"] == 1
    assert summary["full"]["plwsr"] == 0.5  # 10/20 length weight on the one success; the crash counts as 0
    assert summary["no-replan"]["sr"] == 0.0 and summary["no-replan"]["gc"] == 0.5
    assert "| full | 2 | 50.0 (" in markdown(summary)


def test_exploration_goals_keep_their_distance_from_where_the_agent_looked_around():
    view = view_with_wall()
    view.grid[1] = 0  # nothing explored: every free point is a frontier
    nav = Navigator(wall_margin=0.3)
    start = Pose(x=-1.0, z=-1.0, rotation=0, horizon=30)
    nav.update(view, start)
    visited = {(-4, -4)}
    frontier = nav.frontier_goal(view, start, visited)
    assert frontier is not None
    assert not frontier(-4, -3, 0) and not frontier(-2, -2, 0)  # within 1 m of the look-around point
    assert frontier(-4, 0, 0)
    cover = nav.coverage_goal(visited)
    assert cover is not None and not cover(-4, 1, 0) and cover(-4, 2, 0)  # 1.5 m spacing
    everywhere = {(i, j) for i in range(-8, 9, 3) for j in range(-8, 9, 3)}
    assert nav.coverage_goal(everywhere) is None


def test_with_steps_items_carry_the_annotations_step_by_step_instructions():
    from robogpt_cli.evaluation import load_items

    plain = next(load_items([], "valid_seen"))
    stepped = next(load_items([], "valid_seen", with_steps=True))
    assert plain.steps is None and plain.key == stepped.key and plain.instruction == stepped.instruction
    assert stepped.steps and all(isinstance(s, str) and s.strip() for s in stepped.steps)


def test_boxed_in_on_the_map_the_agent_feels_its_way_out_side_by_side():
    """Furniture boxes are nominal: a start the map closes in gets a MoveAhead tried per side, the
    facing side first, never a side already bumped into; in open floor there is nothing to feel."""
    size, res = 80, 0.05
    grid = np.zeros((3, size, size), np.uint8)
    grid[1] = 1
    # a pen of obstacle cells 0.1 m around the lattice point (-1.0, -1.0): all four neighbours blocked
    r0, c0 = int(-1.0 / res + size / 2), int(-1.0 / res + size / 2)
    grid[0, r0 - 3:r0 + 3, c0 - 3] = grid[0, r0 - 3:r0 + 3, c0 + 2] = 1
    grid[0, r0 - 3, c0 - 3:c0 + 3] = grid[0, r0 + 2, c0 - 3:c0 + 3] = 1
    grid[0, 0, 0] = grid[0, -1, -1] = 1  # the room's far corners
    view = MapView({"obstacle": 0, "explored": 1, "Mug": 2}, grid, res, size, (0.0, 0.0))
    nav = Navigator(wall_margin=0.0)
    here = Pose(x=-1.0, z=-1.0, rotation=90, horizon=30)
    nav.update(view, here)
    assert nav.plan(here, lambda i, j, h: (i, j) == (2, 2)) is None
    assert nav.feel_out(here) == ["MoveAhead"]  # facing +x: try that side first
    nav.bumped.add((-3, -4))
    assert nav.feel_out(here) == ["RotateRight", "MoveAhead"]
    nav.bumped |= {(-4, -5), (-4, -3)}
    assert nav.feel_out(here) == ["RotateRight", "RotateRight", "MoveAhead"]
    nav.bumped.add((-5, -4))
    assert nav.feel_out(here) is None  # every side tried
    open_floor = Navigator(wall_margin=0.0)
    open_floor.update(view_with_wall(), Pose(x=-1.0, z=-1.0, rotation=0, horizon=30))
    assert open_floor.feel_out(Pose(x=-1.0, z=-1.0, rotation=0, horizon=30)) is None
