"""The committed `robo` weights: they load in seconds, plan fast, and never return an invalid step,
whatever the spelling, case, politeness or objects of the instruction."""

from __future__ import annotations

import asyncio
import time

import pytest
from robogpt_planner.backends.robo import RoboBackend
from robogpt_planner.model.predictor import RoboModel
from robogpt_planner.model.weights import CONFIG, DEFAULT_DIR, WEIGHTS
from robogpt_planner.plan_validator import validate
from robogpt_shared.contracts.planner import PlanRequest, UnplannableInstruction
from robogpt_shared.plan import Goal, TaskType, expand

pytestmark = pytest.mark.skipif(not (DEFAULT_DIR / WEIGHTS).exists() or not (DEFAULT_DIR / CONFIG).exists(),
                                reason="no committed robo weights (run `robogpt train planner`)")


@pytest.fixture(scope="module")
def robo() -> RoboBackend:
    backend = RoboBackend()
    start = time.perf_counter()
    asyncio.run(backend.warmup())
    assert time.perf_counter() - start < 60  # seconds, not minutes, even on a loaded 2-core box
    return backend


def plan(robo: RoboBackend, text: str, **kw):
    return asyncio.run(robo.plan(PlanRequest(instruction=text, **kw)))


def steps_text(goal: Goal) -> list[str]:
    return [s.text for s in expand(goal)]


def test_weights_stay_small() -> None:
    # the decoder, the slot readers and their configs together
    assert sum(p.stat().st_size for p in DEFAULT_DIR.iterdir() if p.is_file()) < 60 * 1024 * 1024


@pytest.mark.parametrize(("text", "goal"), [
    ("Put a clean sponge on the counter.", Goal(TaskType.PICK_CLEAN_THEN_PLACE, "DishSponge", "CounterTop")),
    ("Put a heated apple slice on the counter.",
     Goal(TaskType.PICK_HEAT_THEN_PLACE, "Apple", "CounterTop", sliced=True)),
    ("Put three pencils in the drawer.", Goal(TaskType.PICK_TWO_OBJ_AND_PLACE, "Pencil", "Drawer", count=3)),
])
def test_clear_instructions_get_the_canonical_plan(robo: RoboBackend, text: str, goal: Goal) -> None:
    assert [s.text for s in plan(robo, text).steps] == steps_text(goal)


@pytest.mark.parametrize("text", [
    "put a clean sponge on the counter",
    "Put a clean sponge on the countr.",
    "Could you please put a clean sponge on the counter? Thank you!",
    "PUT A CLEAN SPONGE ON THE COUNTER",
])
def test_noise_does_not_change_the_plan(robo: RoboBackend, text: str) -> None:
    want = steps_text(Goal(TaskType.PICK_CLEAN_THEN_PLACE, "DishSponge", "CounterTop"))
    assert [s.text for s in plan(robo, text).steps] == want


def test_courtesy_is_not_a_second_sentence() -> None:
    # the template prior is fused into one-sentence goals only; "Thank you!" is no second one
    assert RoboModel._inputs("Hi robot, could you please put the apple away? Thank you so much!", None) == (
        "put the apple away?", None, True)
    assert RoboModel._inputs("The fridge is broken. Put the apple away.", None)[2] is False


# ALFRED valid_seen goals whose plan, wrapped in courtesy, was the decoder's alone before
@pytest.mark.parametrize("text", ["Turn on the lamp in the living room.", "Put a bowl on a table.",
                                  "Put one remote on a chair."])
def test_courtesy_around_an_alfred_goal_changes_nothing(robo: RoboBackend, text: str) -> None:
    polite = f"Hi robot, could you please {text[:1].lower()}{text[1:].rstrip('.')}? Thank you so much!"
    assert [s.text for s in plan(robo, polite).steps] == [s.text for s in plan(robo, text).steps]


@pytest.mark.parametrize("text", [
    "Put the banana in the fridge.", "Water the cactus with the hose.", "asdfgh qwerty zxcv", "???",
    "Put the teddy bear on the bed.", "Throw the newspaper and the watch in the trash, then turn on the floor lamp.",
])
def test_anything_gets_a_valid_plan_or_a_422(robo: RoboBackend, text: str) -> None:
    try:
        result = plan(robo, text)
    except UnplannableInstruction as exc:
        assert exc.status == 422
        return
    assert result.steps and validate(result.steps) is None


@pytest.mark.parametrize("text", ["asdfgh qwerty zxcv", "???", "Tell me a joke.", "Drive the car to the airport."])
def test_no_object_no_plan(robo: RoboBackend, text: str) -> None:
    with pytest.raises(UnplannableInstruction):
        plan(robo, text)


def test_prefix_switches_to_the_stove(robo: RoboBackend) -> None:
    result = plan(robo, "Heat an egg and put it on the counter.", prefix="The microwave is broken, use the stove.")
    assert "Navigate StoveBurner" in [s.text for s in result.steps]


@pytest.mark.parametrize("prefix", ["The faucet works fine.", "The kitchen has a fridge and a table.",
                                    "Our microwave quit working; use a pan on the stove."])
def test_a_prefix_is_a_constraint_not_a_goal(robo: RoboBackend, prefix: str) -> None:
    text = "Wash the bowl and put it in the fridge."
    alone = [s.text for s in plan(robo, text).steps]
    assert [s.text for s in plan(robo, text, prefix=prefix).steps] == alone  # no treatment or place it names


def test_tasks_said_in_sequence_are_read_one_clause_at_a_time(robo: RoboBackend) -> None:
    # read whole, the decoder finds two of the three goals
    text = ("Move a spray bottle to the counter; then move a cool lettuce into the cooking pot, "
            "then place a remote on a couch.")
    want = [Goal(TaskType.PICK_AND_PLACE_SIMPLE, "SprayBottle", "CounterTop"),
            Goal(TaskType.PICK_COOL_THEN_PLACE, "Lettuce", "Pot"),
            Goal(TaskType.PICK_AND_PLACE_SIMPLE, "RemoteControl", "Sofa")]
    assert [s.text for s in plan(robo, text).steps] == [t for g in want for t in steps_text(g)]


def test_latency_is_tens_of_milliseconds(robo: RoboBackend) -> None:
    times = []
    for _ in range(9):
        start = time.perf_counter()
        plan(robo, "Put a chilled tomato in the microwave.")
        times.append(time.perf_counter() - start)
    assert sorted(times)[4] < 0.25  # p50; the bench (docs/planner_model.md) measures it properly


def test_a_batch_answers_what_one_by_one_answers(robo: RoboBackend) -> None:
    requests = [
        PlanRequest(instruction="Put a chilled tomato in the microwave."),
        PlanRequest(instruction="Tell me a joke."),  # 422 in the batch as alone
        PlanRequest(instruction="Put a washed mug in the coffee machine.",
                    steps=["Go to the sink.", "Pick up the mug.", "Rinse it.", "Put it in the coffee machine."]),
        PlanRequest(instruction="Heat an egg and put it on the counter.", prefix="The microwave is broken, use the stove."),
        PlanRequest(instruction="Throw the newspaper and the watch in the trash, then turn on the floor lamp."),
        PlanRequest(instruction="slice a tomato, put the knife in the sink and the slice in the fridge"),
        PlanRequest(instruction="Put a watch in a drawer, then wash a tomato slice. After that, put a hot potato "
                                "on the table."),
    ]
    batch = asyncio.run(robo.plan_batch(requests))
    for request, got in zip(requests, batch, strict=True):
        try:
            alone = asyncio.run(robo.plan(request))
        except UnplannableInstruction as exc:
            assert isinstance(got, UnplannableInstruction) and got.code == exc.code
            continue
        assert [s.text for s in got.steps] == [s.text for s in alone.steps]


def test_with_steps_the_goal_text_says_how_many_goals_there_are(robo: RoboBackend) -> None:
    # an ALFRED valid_seen annotation: read with its steps, the decoder finds a second goal
    # (pick two remote controls: the steps mention two); the goal sentence alone is one task
    goal = "Move a watch from a television stand to a small side table."
    steps = ["Walk very slightly to the left then turn right towards the watch on the TV stand.",
             "Pick up the watch on the TV stand which is to the right of the television.",
             "Turn right and walk to the small side table to the right of the television that contains two remote controls.",
             "Put the watch on top of the credit card on the table."]
    result = plan(robo, goal, steps=steps)
    assert [s.text for s in result.steps] == steps_text(Goal(TaskType.PICK_AND_PLACE_SIMPLE, "Watch", "SideTable"))
    # a compound goal keeps its goals, steps or not
    compound = plan(robo, "slice a tomato, put the knife in the sink and the slice in the fridge",
                    steps=["Pick up the knife.", "Slice the tomato.", "Put the knife in the sink.",
                           "Pick up a tomato slice.", "Put the slice in the fridge."])
    texts = [s.text for s in compound.steps]
    assert "Put Knife" in texts and texts.count("Put TomatoSliced") == 1 and "Navigate Fridge" in texts
