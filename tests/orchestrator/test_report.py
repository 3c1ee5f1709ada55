"""The evaluation's tables, against ALFRED's eval_task.py on hand-worked episodes, a refused one
included; the intervals; annotations and sampling."""

from __future__ import annotations

import json

import pytest
from robogpt_shared.contracts.episode import AlfredTask, EpisodeMetrics

from robogpt_cli.evaluation import Item, load_items, sample, table
from robogpt_orchestrator.report import bootstrap_gc, csv_text, markdown, wilson


def _row(key, task_type, **metrics):
    return {"key": key, "ablation": "full", "task_type": task_type, "metrics": metrics or None}


# Three episodes, worked by hand as ALFRED's eval_task.py scores them (s_spl = s * min(1, L*/t),
# pc_spl = gc * min(1, L*/t); SR = mean s; GC = sum completed / sum total; PLW* = sum(x_spl * L*) / sum L*):
#  A succeeds, 2/2 conditions, L* 10, t 20: s_spl 0.5, pc_spl 0.5
#  B fails, 1/3, L* 30, t 15: s_spl 0, pc_spl 1/3
#  C is refused by the planner: an agent that does nothing, 0/2 at the start, L* 20, t 0: 0, 0
ROWS = [
    _row("a", "pick_and_place_simple", success=True, goal_conditions_met=2, goal_conditions_total=2, steps=20,
         expert_steps=10, hlp_correct=True),
    _row("b", "pick_and_place_simple", success=False, goal_conditions_met=1, goal_conditions_total=3, steps=15,
         expert_steps=30, hlp_correct=True),
    {**_row("c", "look_at_obj_in_light", success=False, goal_conditions_met=0, goal_conditions_total=2, steps=0,
            expert_steps=20, hlp_correct=False), "status": "failed", "not_run": True,
     "failure": "unplannable_instruction"},
]


def _table(tmp_path, rows):
    results = tmp_path / "results.jsonl"
    results.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return table(results, ["full"])["full"]


def test_alfred_metrics_by_hand_with_a_refused_episode(tmp_path):
    t = _table(tmp_path, ROWS)
    assert t["n"] == 3 and t["sr"] == pytest.approx(1 / 3)
    assert t["gc"] == pytest.approx(3 / 7)  # the refused episode's 2 conditions are in the denominator
    assert t["plwsr"] == pytest.approx(5 / 60)  # its expert length 20 is in the path-length denominator
    assert t["plwgc"] == pytest.approx((5 + 10) / 60)
    assert t["hlp_acc"] == pytest.approx(2 / 3) and t["not_run"] == 1 and t["unscored"] == 0
    # scored the old way (a stub of 1 condition, no expert length) it would have read higher
    stub = _table(tmp_path, [*ROWS[:2], {"key": "c", "ablation": "full", "metrics": None}])
    assert stub["gc"] > t["gc"] and stub["plwsr"] > t["plwsr"] and stub["unscored"] == 1


def test_per_task_type_blocks_add_up_to_the_whole(tmp_path):
    t = _table(tmp_path, ROWS)
    by = t["by_task_type"]
    assert list(by) == ["pick_and_place_simple", "look_at_obj_in_light"]
    assert by["pick_and_place_simple"]["n"] == 2 and by["pick_and_place_simple"]["sr"] == 0.5
    assert by["look_at_obj_in_light"]["sr"] == 0.0 and by["look_at_obj_in_light"]["gc"] == 0.0
    assert sum(b["n"] for b in by.values()) == t["n"]


def test_wilson_interval_matches_the_textbook_values():
    lo, hi = wilson(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson(0, 20)[0] == 0.0 and wilson(20, 20)[1] == pytest.approx(1.0) and wilson(0, 0) == (0.0, 0.0)


def test_the_gc_bootstrap_is_seeded_and_brackets_the_estimate():
    ms = [EpisodeMetrics(success=i % 3 == 0, goal_conditions_met=i % 4, goal_conditions_total=3 + i % 2, steps=9)
          for i in range(60)]
    gc = sum(m.goal_conditions_met for m in ms) / sum(m.goal_conditions_total for m in ms)
    lo, hi = bootstrap_gc(ms)
    assert lo < gc < hi and (lo, hi) == bootstrap_gc(ms)


def test_the_written_tables_name_their_setting(tmp_path):
    t = {"full": _table(tmp_path, ROWS)}
    setting = {"split": "valid_seen", "instructions": "goal only", "commit": "abc123"}
    md = markdown(t, setting, {"full": "robo planner, Re-Plan on, gt perception"})
    assert md.startswith("Setting: split valid_seen; instructions goal only; commit abc123")
    assert "| look_at_obj_in_light | 1 | 0.0 (" in md and "`full`: robo planner" in md
    lines = csv_text(t, setting).splitlines()
    assert lines[0] == "# split: valid_seen" and lines[3].startswith("ablation,task_type,n,sr,gc")
    assert lines[4].startswith("full,all,3,0.3333,0.4286") and len(lines) == 4 + 1 + 2


def test_every_annotation_of_a_trajectory_is_an_episode():
    all_items = list(load_items([], "valid_seen"))
    first = list(load_items([], "valid_seen", annotations="first"))
    assert len(all_items) == 820 and len(first) == 251  # ALFRED's valid_seen: 820 (trajectory, annotation) pairs
    assert len({i.instruction for i in all_items}) > 780 and all(i.key.endswith("/ann_0") for i in first)


def test_a_sample_is_even_across_task_types_and_keeps_a_trajectorys_annotations_together():
    items = [Item(f"{t}-{n}/ann_{k}", None, "x", task_type=t, trajectory=f"{t}-{n}")
             for t in ("a", "b", "c") for n in range(10 if t == "a" else 4) for k in range(3)]
    first = sample(items, limit=18)
    assert [i.task_type for i in first[::3]] == ["a", "b", "c", "a", "b", "c"]
    assert sample(items, every=2) == [i for i in sample(items) if int(i.trajectory.split("-")[1]) % 2 == 0]
    assert len(sample(items, every=2)) == 3 * (5 + 2 + 2)


def test_the_leaderboard_export_reads_back_in_alfreds_format(tmp_path):
    from robogpt_orchestrator.export import ExportError, api_actions, check, leaderboard

    steps = [["RotateRight", None, True, 0, 0, 0, 90, 30, None],
             ["PickupObject", "Apple|+01.00|+00.90|-01.00", True, 1, 0, 0, 90, 30, None],
             ["PutObject", "Fridge|+02.00|+00.00|-01.00", False, 3, 0, 0, 90, 30, "closed"],
             ["OpenObject", "Fridge|+02.00|+00.00|-01.00", True, 3, 0, 0, 90, 30, None],
             ["PutObject", "Fridge|+02.00|+00.00|-01.00", True, 4, 0, 0, 90, 30, None]]
    rows = [{"key": "valid_seen/pick_cool-Apple/trial_T20190908_111836_482484/ann_1", "ablation": "full",
             "steps": steps},
            {"key": "valid_seen/pick_cool-Apple/trial_T20190908_111836_482484/ann_0", "ablation": "full",
             "task_id": "trial_T20190908_111836_482484", "repeat_idx": 0, "steps": steps[:1]},
            {"key": "x", "ablation": "no-replan", "steps": []}]
    doc = json.loads(json.dumps(leaderboard(rows, "tests_seen", "full")))
    check(doc)
    assert doc["tests_unseen"] == [] and [len(e["trial_T20190908_111836_482484"]) for e in doc["tests_seen"]] == [1, 5]
    put = doc["tests_seen"][1]["trial_T20190908_111836_482484"][4]
    assert put == {"action": "PutObject", "objectId": "Apple|+01.00|+00.90|-01.00",
                   "receptacleObjectId": "Fridge|+02.00|+00.00|-01.00", "forceAction": True, "placeStationary": True}
    assert api_actions(steps)[0] == {"action": "RotateRight", "forceAction": True}
    with pytest.raises(ExportError):
        leaderboard(rows, "valid_seen", "full")
    with pytest.raises(ExportError):
        check({"tests_seen": [{"not a trial": []}], "tests_unseen": []})


async def test_a_refused_episode_is_scored_with_its_tasks_real_goal_and_expert_length():
    from types import SimpleNamespace

    from robogpt_simulator.inprocess import InProcessSimulatorClient

    from robogpt_cli.evaluation import null_metrics

    item = next(i for i in load_items([], "valid_seen", annotations="first")
                if i.task_type == "pick_two_obj_and_place")
    m = await null_metrics(SimpleNamespace(simulator=InProcessSimulatorClient()), item)
    assert m is not None and not m.success and m.steps == 0 and m.hlp_correct is False
    assert m.goal_conditions_total >= 2 and m.goal_conditions_met < m.goal_conditions_total
    assert m.expert_steps and m.expert_steps > 10
    bad = Item("x", AlfredTask(trajectory="valid_seen/none/none"), "x")
    assert await null_metrics(SimpleNamespace(simulator=InProcessSimulatorClient()), bad) is None


def test_an_ablation_is_full_or_its_changes_and_has_one_name():
    from robogpt_cli.evaluation import UnknownAblation, ablation_options, canonical, legend

    assert ablation_options("full") == {"planner_backend": "robo", "replan": True, "perception_backend": "learned"}
    assert ablation_options("gt-perception")["perception_backend"] == "gt"
    assert canonical("no-replan+gt-perception") == canonical(" gt-perception + no-replan ") == "gt-perception+no-replan"
    assert ablation_options("gt-perception+no-replan") == {"planner_backend": "robo", "replan": False,
                                                           "perception_backend": "gt"}
    for bad in ("learned-perception", "gt-perception+", "no-roboplanner+reference-plans", "no-replan+no-replan"):
        with pytest.raises(UnknownAblation):
            canonical(bad)
    text = legend(["full", "no-replan+gt-perception"])
    assert list(text) == ["full", "gt-perception+no-replan"] and "learned" in text["full"]
    assert list(legend(["no-replan"])) == ["full", "no-replan"]  # what the other rows are read against
    assert "ground-truth perception" in text["gt-perception+no-replan"] and "Re-Plan off" in text["gt-perception+no-replan"]


def test_results_of_a_name_under_another_definition_are_refused(tmp_path):
    from robogpt_cli.evaluation import StaleResults, table

    results = tmp_path / "results.jsonl"
    old_full = {"key": "a", "ablation": "full", "options": {"planner_backend": "robo", "replan": True,
                                                             "perception_backend": "gt"},
                "metrics": {"success": True, "goal_conditions_met": 1, "goal_conditions_total": 1, "steps": 5,
                            "expert_steps": 5}}
    results.write_text(json.dumps(old_full) + "\n")
    with pytest.raises(StaleResults, match="perception_backend"):
        table(results, ["full"])
    assert table(results, ["gt-perception"])["gt-perception"]["n"] == 0  # another name: not these rows


def test_perception_pairs_differ_in_perception_alone():
    from robogpt_cli.evaluation import perception_pairs

    assert perception_pairs(["gt-perception", "full", "no-replan", "gt-perception+no-replan"]) == [
        ("gt-perception", "full"), ("gt-perception+no-replan", "no-replan")]
    assert perception_pairs(["gt-perception", "no-replan"]) == []  # two changes apart: not a perception pair
