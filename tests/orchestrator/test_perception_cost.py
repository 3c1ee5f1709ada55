"""perception_cost: the episodes lost to perception, put down to what the learned run's steps show."""

from __future__ import annotations

from robogpt_orchestrator.perception_cost import episode_errors, markdown, object_type, perception_cost

PLAN = ["Navigate Mug", "Pickup Mug", "Navigate CounterTop", "Put Mug"]


def step(action, object_id=None, success=True, plan_step=None, error=None):
    return [action, object_id, success, plan_step, 0.0, 0.0, 0.0, 30.0, error]


GOOD = [step("MoveAhead", plan_step=0), step("PickupObject", "Mug|+01.00|+00.90|-01.00", plan_step=1),
        step("MoveAhead", plan_step=2), step("PutObject", "CounterTop|+01.21|+00.94|+00.46", plan_step=3)]


def row(key, ablation, success, steps=GOOD, **extra):
    return {"key": key, "ablation": ablation, "plan": PLAN, "steps": steps, "replans": 0, "replan_records": [],
            "metrics": {"success": success}, **extra}


def test_object_types_of_ids():
    assert object_type("Mug|+01.00|+00.90|-01.00") == "Mug"
    assert object_type("Apple|+01.00|+00.90|-01.00|AppleSliced_2") == "AppleSliced"
    assert object_type("Sink|+03.08|+00.89|+00.09|SinkBasin") == "SinkBasin"


def test_a_right_run_has_no_errors_and_search_openings_are_not_wrong_types():
    search = [step("OpenObject", "Cabinet|+00.1|+01.5|-01.9", plan_step=0), *GOOD]
    assert episode_errors(row("a", "gt", True, search)) == {
        "wrong_type": 0, "moves_failed": 0, "out_of_reach": 0, "replans": 0, "target_not_found": 0}


def test_the_wrong_type_the_wrong_receptacle_and_a_substitute():
    wrong = [GOOD[0], step("PickupObject", "Cup|+01.00|+00.90|-01.00", plan_step=1), GOOD[2],
             step("PutObject", "DiningTable|+01.2|+00.9|+00.4", plan_step=3)]
    assert episode_errors(row("a", "m", False, wrong))["wrong_type"] == 2
    substituted = row("a", "m", True, wrong, replan_records=[{"target": "Mug", "replacement": "Cup"}])
    assert episode_errors(substituted)["wrong_type"] == 1  # Re-Plan chose the cup: only the table is wrong


def test_lost_episodes_are_put_down_to_their_first_error():
    blocked = [step("MoveAhead", success=False, plan_step=0, error="MoveAhead blocked: (1.00, 2.00) is not a "
                    "reachable position"), *GOOD[:3],
               step("PutObject", "CounterTop|+01.21|+00.94|+00.46", False, 3, "CounterTop|… is not visible (out of "
                    "view or further than 1.5 m)")]
    wrong = [GOOD[0], step("PickupObject", "Cup|+01.00|+00.90|-01.00", plan_step=1), *GOOD[2:]]
    rows = [row(k, "gt", True) for k in "abcdef"] + [
        row("a", "m", False, failure="target_not_found"),
        row("b", "m", False, wrong),
        row("c", "m", False, blocked),
        row("d", "m", False),
        row("e", "m", True),
        row("f", "m", False, steps=[], not_run=True, metrics=None),
        row("g", "m", True),  # only the learned ablation ran it: not compared
    ]
    cost = perception_cost(rows, "gt", "m")
    assert cost["n"] == 6 and cost["sr"] == {"gt": 1.0, "m": 1 / 6}
    assert cost["lost_to_perception"] == {"not_run": 1, "missed_object": 1, "wrong_type": 1, "depth_map": 1,
                                          "other": 1}
    assert cost["won_by_perception"] == 0
    assert cost["per_episode"]["m"]["moves_failed"] == 1 / 6 and cost["per_episode"]["gt"]["moves_failed"] == 0
    text = markdown(cost)
    assert "`m` against `gt` on the same 6 episodes" in text and "| wrong type | 1 |" in text
