"""Match: free-text subgoals → canonical steps."""

from pathlib import Path

import pytest
from robogpt_planner.match import Matcher, MatchError
from robogpt_planner.prompt import parse_subgoals
from robogpt_planner.subgoal_text import subgoals
from robogpt_planner.training.evaluate import evaluate_match, load_records
from robogpt_shared.plan import read_jsonl, reference_plan

ROOT = Path(__file__).resolve().parents[2]
MATCHER = Matcher()


def texts(steps):
    return [s.text for s in steps]


@pytest.mark.parametrize("path", ["data/alfred/alfred_valid_seen.jsonl.zst", "data/planner/generalization_dev.jsonl"])
def test_rendered_subgoals_match_back_exactly(path):
    """Every reference plan, written as LLM-style subgoals, is read back to the same plan."""
    records = list(read_jsonl(ROOT / path))
    for record in records:
        plan = reference_plan(record)
        assert MATCHER.match(subgoals(plan)) == plan, record.get("id")


@pytest.mark.parametrize(("subgoals_", "expected"), [
    (["find a fridge", "grab the butter knife", "put it in the microwave"],
     ["Navigate Fridge", "Navigate ButterKnife", "Pickup ButterKnife",  # no knife is kept in a fridge: go to it
      "Navigate Microwave", "Open Microwave", "Put ButterKnife", "Close Microwave"]),
    (["find a fridge", "grab the egg", "put it in the microwave"],
     ["Navigate Fridge", "Open Fridge", "Pickup Egg", "Close Fridge",  # an egg can be: taken from the fridge
      "Navigate Microwave", "Open Microwave", "Put Egg", "Close Microwave"]),
    (["find a ladle", "pick up the ladle", "find a sink", "put down the ladle", "done"],
     ["Navigate Ladle", "Pickup Ladle", "Navigate SinkBasin", "Put Ladle"]),
    (["Navigation CounterTop", "PickupObject AppleSliced", "ToggleObjectOn DeskLamp"],
     ["Navigate CounterTop", "Pickup AppleSliced", "ToggleOn DeskLamp"]),
    (["Navigate Fridge", "Open Fridge", "Put Egg", "Close Fridge"],
     ["Navigate Fridge", "Open Fridge", "Put Egg", "Close Fridge"]),
    (["Open the microwave, cut the apple, close the microwave."], ["Open Microwave", "Slice Apple", "Close Microwave"]),
    (["pick up the mug", "heat the mug", "put it on the counter"],
     ["Pickup Mug", "Navigate Microwave", "Open Microwave", "Put Mug", "Close Microwave", "ToggleOn Microwave",
      "ToggleOff Microwave", "Open Microwave", "Pickup Mug", "Close Microwave", "Navigate CounterTop", "Put Mug"]),
    (["grab a slice of bread", "rinse it in the tub"],
     ["Pickup BreadSliced", "Navigate BathtubBasin", "Put BreadSliced", "ToggleOn Faucet", "ToggleOff Faucet",
      "Pickup BreadSliced"]),
    (["Turn around, walk forward and go to the refrigerator.", "Take the tomato out of the fridge."],
     ["Navigate Fridge", "Open Fridge", "Pickup Tomato", "Close Fridge"]),
    (["turn the lamp on"], ["ToggleOn DeskLamp"]),
    (["switch on the stove"], ["ToggleOn StoveKnob"]),
])
def test_examples(subgoals_, expected):
    assert texts(MATCHER.match(subgoals_)) == expected


@pytest.mark.parametrize("bad", [["hello there"], ["pick up the banana"], ["find the spaceship"]])
def test_unmatched_subgoals_raise(bad):
    with pytest.raises(MatchError) as info:
        MATCHER.match(bad)
    assert info.value.subgoal == bad[0]


def test_parse_model_answers():
    assert parse_subgoals('{"subgoals": ["find a apple", "pick up the apple"]}') == ["find a apple", "pick up the apple"]
    assert parse_subgoals('Here:\n1. find a apple\n2) pick up the apple\n\nThanks') == ["find a apple", "pick up the apple"]
    assert parse_subgoals("find a apple\npick up the apple\n\n### Instruction:\nmore") == ["find a apple", "pick up the apple"]
    assert parse_subgoals('["find a apple"]') == ["find a apple"]
    assert parse_subgoals('{"subgoals": 3}') == [] and parse_subgoals("") == []


def test_llm_planner_step_instructions():
    """Measured on human step-by-step text (LLM-Planner's 98 usable tasks, 872 subgoals, labels from
    its gold_traj): a floor under the figure docs/planner.md reports."""
    report = evaluate_match(MATCHER, load_records(ROOT / "data/planner/match_llm_planner.jsonl"))
    assert report["subgoals"] == 872
    assert report["exact"] >= 0.50 and report["first_action_acc"] >= 0.74, report


def test_embeddings_resolve_words_the_lexicon_lacks():
    pytest.importorskip("sentence_transformers")
    from robogpt_planner.embed import TypeEmbedder

    matcher = Matcher(TypeEmbedder(), min_similarity=0.55)
    assert texts(matcher.match(["find the wastepaper basket"])) == ["Navigate GarbageCan"]
    assert texts(matcher.match(["grab the chef's knife"])) == ["Pickup Knife"]
    with pytest.raises(MatchError):
        matcher.match(["find the spaceship"])


from hypothesis import given, settings
from hypothesis import strategies as st

WORDS = ["find", "pick up", "put", "the", "it", "in", "apple", "fridge", "open", "close", "turn on", "lamp",
         "slice", "knife", "heat", "wash", "banana", "left", "go to", ",", "and", "then", "sink", "a", "mug"]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.lists(st.sampled_from(WORDS), max_size=8).map(" ".join) | st.text(max_size=40), max_size=5))
def test_any_subgoals_give_valid_steps_or_a_match_error(subgoals_):
    try:
        steps = MATCHER.match(subgoals_)
    except MatchError:
        return
    names = MATCHER.ontology.objects
    assert all(s.object in names for s in steps)
