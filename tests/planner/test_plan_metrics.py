"""The PlanStep contract, its text form, HLP ACC and step accuracy."""

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError
from robogpt_shared.plan import (
    Action,
    PlanStep,
    parse_plan_text,
    plan_text,
    plans_equal,
    score,
    step,
    step_accuracy,
    step_distance,
)


def test_step_text_round_trip():
    s = PlanStep.parse("navigate sink basin")
    assert s == PlanStep(action=Action.NAVIGATE, object="SinkBasin")
    assert str(s) == "Navigate SinkBasin"
    plan = [step("Navigate", "Fridge"), step("Open", "Fridge")]
    assert parse_plan_text(plan_text(plan)) == plan
    assert parse_plan_text("Navigate Fridge, Open Fridge") == plan


@pytest.mark.parametrize("bad", ["", "Navigate", "Fly Fridge", "Navigate Unicorn", "Pickup "])
def test_malformed_steps_are_rejected(bad):
    with pytest.raises(ValueError):
        PlanStep.parse(bad)


def test_contract_rejects_unknown_fields_and_types():
    with pytest.raises(ValidationError):
        PlanStep.model_validate({"action": "Navigate", "object": "Fridge", "extra": 1})
    with pytest.raises(ValidationError):
        PlanStep.model_validate({"action": "Teleport", "object": "Fridge"})
    with pytest.raises(ValidationError):
        PlanStep.model_validate({"action": "Navigate", "object": "Moon"})
    assert PlanStep.model_validate({"action": "Put", "object": "apple sliced"}).object == "AppleSliced"


def test_json_schema_snapshot():
    schema = PlanStep.model_json_schema()
    assert schema["properties"]["action"]["$ref"] == "#/$defs/Action"
    assert schema["$defs"]["Action"]["enum"] == [
        "Navigate", "Pickup", "Put", "Open", "Close", "ToggleOn", "ToggleOff", "Slice",
    ]
    assert schema["required"] == ["action", "object"] and schema["additionalProperties"] is False


A = [step("Navigate", "Apple"), step("Pickup", "Apple"), step("Navigate", "Fridge"), step("Put", "Apple")]


def test_step_accuracy_and_distance():
    assert step_distance(A, A) == 0 and step_accuracy(A, A) == 1.0
    assert step_distance(A[:3], A) == 1 and step_accuracy(A[:3], A) == 0.75
    swapped = [A[0], A[1], step("Navigate", "Microwave"), A[3]]
    assert step_distance(swapped, A) == 1
    assert step_accuracy(A + A + A, A) == pytest.approx(1 - 8 / 4)  # unclipped, as the spec writes it
    assert step_accuracy([], []) == 1.0 and step_accuracy(A, []) == 0.0


def test_hlp_report_counts_per_type():
    report = score([
        ("simple", A, A),
        ("simple", A[:3], A),
        ("heat", A, A),
        ("heat", None, A),  # planner failed
    ])
    d = report.as_dict()
    assert d["n"] == 4 and d["correct"] == 2 and d["hlp_acc"] == 0.5
    assert d["per_type"]["simple"] == {"hlp_acc": 0.5, "n": 2, "correct": 1, "step_acc": 0.875}
    assert d["per_type"]["heat"]["step_acc"] == 0.5
    assert plans_equal(A, list(A)) and not plans_equal(A, A[::-1])


steps = st.builds(
    step,
    st.sampled_from([a.value for a in Action]),
    st.sampled_from(["Apple", "Fridge", "Knife", "SinkBasin", "AppleSliced"]),
)


@given(st.lists(steps, max_size=8), st.lists(steps, max_size=8))
def test_distance_is_a_metric(a, b):
    assert step_distance(a, b) == step_distance(b, a)
    assert (step_distance(a, b) == 0) == plans_equal(a, b)
    assert abs(len(a) - len(b)) <= step_distance(a, b) <= max(len(a), len(b))
