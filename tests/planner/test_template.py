"""The template backend: a real classifier over ALFRED slots, decoded into valid plans only."""

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robogpt_planner.slots import SlotModel
from robogpt_planner.template_decode import apply_text_rules, decode_goal
from robogpt_planner.training.fit_template import fit_slot_model
from robogpt_shared.contracts.planner import PlanRequest, UnplannableInstruction
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, TaskType, expand, plan_task_type, plans_equal, reference_plan

DATA = Path(__file__).parent / "data"
EXAMPLES = [json.loads(line) for line in (DATA / "plan_examples.jsonl").read_text().splitlines() if line.strip()]


async def plan(template, instruction, **kw):
    return await template.plan(PlanRequest(instruction=instruction, **kw))


def valid(steps) -> bool:
    names = load_ontology().objects
    return bool(steps) and all(s.object in names for s in steps)


async def test_shipped_model_on_worked_examples(template):
    """The spec's 24 worked examples (valid_seen, never trained on): most exactly right."""
    hits = 0
    for record in EXAMPLES:
        result = await plan(template, record["instruction"])
        hits += plans_equal(result.steps, reference_plan(record))
    assert hits >= 18, hits


async def test_steps_select_the_steps_model(template):
    record = EXAMPLES[0]
    result = await plan(template, "examine the credit card", steps=["pick up the card", "turn on the floor lamp"])
    assert result.steps == reference_plan(record)
    assert template.model.startswith("template-tfidf-svm@")


@pytest.mark.parametrize(
    "instruction",
    [
        "put a clean bar of soap in the tub",  # lower case
        "Put a clen bar of sopa in the tubb.",  # typos
        "Could you please be so kind as to put a clean bar of soap in the tub? Thank you!",  # politeness
    ],
)
async def test_robust_to_case_typos_politeness(template, instruction):
    result = await plan(template, instruction)
    assert result.steps == reference_plan(EXAMPLES[8]), [str(s) for s in result.steps]


async def test_unknown_objects_still_give_valid_plans(template):
    for text in ["Put the banana in the fridge.", "Microwave the burrito and leave it on the table.", "zzz qqq"]:
        try:
            result = await plan(template, text)
        except UnplannableInstruction:
            continue
        assert valid(result.steps) and plan_task_type(result.steps) != "other"


async def test_no_known_word_is_a_clear_422(template):
    with pytest.raises(UnplannableInstruction):
        await plan(template, "§§§ ¶¶¶")


async def test_rules_count_presliced_and_environment(template):
    three = await plan(template, "Put three pencils in the drawer.")
    assert [str(s) for s in three.steps].count("Put Pencil") == 3
    stove = await plan(template, "Put a heated egg on the counter.", prefix="There is a stove and no microwave.")
    assert "ToggleOn StoveKnob" in [str(s) for s in stove.steps]
    sliced = apply_text_rules(Goal(TaskType.PICK_AND_PLACE_SIMPLE, "Apple", "Fridge", sliced=True),
                              "The apple has already been sliced. Put a slice in the fridge.", None)
    assert expand(sliced)[0].object == "AppleSliced"


def test_decode_respects_the_ontology():
    """Scores that favour an impossible combination (a lamp as parent, a bowl into a mug) are decoded
    to the best allowed one."""
    scores = {
        "task_type": {"pick_and_place_simple": 1.0, "look_at_obj_in_light": 0.2},
        "object": {"Bowl": 1.0, "Apple": 0.5},
        "parent": {"DeskLamp": 2.0, "Mug": 1.5, "Fridge": 0.4, "None": 0.0},
        "mrecep": {"None": 1.0},
        "toggle": {"None": 1.0, "DeskLamp": 0.0},
        "sliced": {"False": 1.0, "True": -1.0},
    }
    goal = decode_goal(scores)
    assert (goal.task_type, goal.object, goal.parent) == (TaskType.PICK_AND_PLACE_SIMPLE, "Bowl", "Fridge")


def test_fit_save_load_round_trip(tmp_path):
    records = [dict(r, low_level=["go", "do it"]) for r in EXAMPLES] * 3
    model = fit_slot_model(records, with_steps=False)
    model.save(tmp_path / "m.npz")
    loaded = SlotModel.load(tmp_path / "m.npz")
    texts = ["put the apple in the trash", "look at a disc under a lamp"]
    a, b = model.scores(texts), loaded.scores(texts)
    for slot in a[0]:
        assert max(a[0][slot], key=a[0][slot].get) == max(b[0][slot], key=b[0][slot].get)
    assert loaded.meta["n_train"] == len(records) and loaded.meta["train_fingerprint"]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(min_size=1, max_size=200).filter(str.strip))
async def test_any_text_gives_a_valid_plan_or_422(template, text):
    try:
        result = await plan(template, text)
    except ServiceError as exc:
        assert exc.status == 422
        return
    assert valid(result.steps)


def test_spelling_and_politeness_normalisation(template):
    model = template._models[False]
    assert model.spell("put the aple in the fridg") == "put the apple in the fridge"
    from robogpt_planner.slots import model_text

    assert model_text("Hi robot, could you please put the apple away? Thank you so much!").startswith("put the apple away? || ")


def test_perturbations_are_deterministic():
    from robogpt_planner.training.evaluate import perturb

    text = "Put a clean bar of soap in the tub."
    assert perturb(text, "typos", 3) == perturb(text, "typos", 3)
    assert any(perturb(text, "typos", seed) != text for seed in range(10))
    assert perturb(text, "lower", 0) == text.lower()
    assert perturb(text, "polite", 0).startswith("Hi robot, could you please put a clean")
    with pytest.raises(ValueError):
        perturb(text, "shout", 0)


def test_the_phrases_that_settle_a_slot_are_read_again_as_words_of_their_own():
    from robogpt_planner.slots import goal_roles, model_text, step_roles

    assert goal_roles("move a magazine from the bed to the side table.") == (
        "zdthe zdside zdtable zfthe zfbed zoa zomagazine")
    assert goal_roles("wash the fork") == "zothe zofork"
    steps = ["walk to the counter.", "pick up the mug on the counter.", "go to the cabinet.", "put the mug in the cabinet."]
    assert step_roles(steps).split() == ["zlput", "zlthe", "zlmug", "zlin", "zlthe", "zlcabinet", "zmgo", "zmto", "zmthe",
                                         "zmcabinet", "zppick", "zpup", "zpthe", "zpmug", "zpon", "zpthe", "zpcounter"]
    assert step_roles(["pick up the knife.", "slice the bread.", "take a slice."]).split()[-3:] == ["zqtake", "zqa", "zqslice"]
    assert model_text("Put a mug away.", [s.title() + "  " for s in steps] + ["  "]) == (
        "put a mug away. || " + goal_roles("put a mug away.") + " | " + " ".join(steps) + " || " + step_roles(steps))


@pytest.mark.parametrize(("goal", "steps", "receptacle"), [
    ("Put the toilet paper by the toilet.", ["Go to the sink across the room.", "Pick up the toilet paper roll in the sink.",
     "Turn around and go to the toilet.", "Put the toilet paper roll on the hanger next to the toilet."], "ToiletPaperHanger"),
    ("Put a plate with a spoon away.", ["Walk to the round table.", "Pick up the spoon on the table.",
     "Step to the right to the plate on the table.", "Put the spoon on the plate.", "Pick up the plate from the table.",
     "Turn around and walk to the coffee maker, look up at the cabinet.", "Put the plate in the cabinet."], "Cabinet"),
])
def test_with_steps_the_receptacle_is_where_the_last_step_puts_the_object(template, goal, steps, receptacle):
    # without the step roles both went where the words are many: the toilet, the table
    assert template.goals([PlanRequest(instruction=goal, steps=steps)])[0].parent == receptacle
