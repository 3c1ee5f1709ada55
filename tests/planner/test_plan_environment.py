"""Environment statements (robogpt_shared.plan.environment): what `parse_environment` reads and how
`adapt` changes a goal. Sentences of their own, none from the hand-written sets."""

import pytest
from robogpt_shared.plan import Environment, TaskType, adapt, expand, merge, parse_environment
from robogpt_shared.plan.expand import Goal as G

T = TaskType


@pytest.mark.parametrize(
    ("prefix", "goal", "changed"),
    [
        ("There is a stove and no microwave.", G(T.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop"),
         {"heat_source": "StoveBurner", "vessel": "Pan"}),
        ("Microwave's broken, so use the stove", G(T.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop"),
         {"heat_source": "StoveBurner"}),
        ("No microwave here, but there is a pot.", G(T.PICK_HEAT_THEN_PLACE, "Potato", "CounterTop"), {"vessel": "Pot"}),
        ("The bathroom has no sink.", G(T.PICK_CLEAN_THEN_PLACE, "SoapBar", "CounterTop"), {"basin": "BathtubBasin"}),
        ("This room has no desk lamp, just a tall floor lamp.",
         G(T.LOOK_AT_OBJ_IN_LIGHT, "CreditCard", toggle="DeskLamp"), {"toggle": "FloorLamp"}),
        ("There is a microwave and a sink.", G(T.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop"), {"heat_source": "Microwave"}),
    ],
)
def test_environment_prefix_rules(prefix, goal, changed):
    adapted = adapt(goal, parse_environment(prefix))
    for slot, value in changed.items():
        assert getattr(adapted, slot) == value


def test_environment_parse_present_and_absent():
    env = parse_environment("There is a stove and no microwave.")
    assert "Microwave" in env.absent and "StoveBurner" in env.present
    assert parse_environment(None).empty and parse_environment("Hello there.").empty


@pytest.mark.parametrize(("text", "absent"), [
    ("Our microwave's dead.", "Microwave"),
    ("The microwave is unplugged and won't work.", "Microwave"),
    ("The microwave doesn't turn on.", "Microwave"),
    ("We don't have a microwave.", "Microwave"),
    ("The kitchen sink is clogged.", "SinkBasin"),
    ("The sink is out of service today.", "SinkBasin"),
    ("The desk lamp has no bulb.", "DeskLamp"),
    ("The floor lamp seems busted.", "FloorLamp"),
])
def test_everyday_ways_of_saying_an_appliance_cannot_be_used(text, absent):
    env = parse_environment(text)
    assert env.absent == {absent} and env.constrains


@pytest.mark.parametrize("text", ["The fridge is next to the window.", "The lights in the kitchen are off.",
                                  "Put the pan on the stove.", "Use it to turn on the light."])
def test_naming_is_no_constraint(text):
    assert not parse_environment(text).constrains


def test_the_one_to_use_is_chosen_and_changes_the_expansion():
    env = parse_environment("The sink is clogged, so use the tub.")
    assert env.absent == {"SinkBasin"} and env.chosen == {"BathtubBasin"}
    assert adapt(G(T.PICK_CLEAN_THEN_PLACE, "Cloth", "Dresser"), parse_environment("Please use the bathtub.")).basin \
        == "BathtubBasin"
    heated = adapt(G(T.PICK_HEAT_THEN_PLACE, "Egg", "Plate"), parse_environment("Use the skillet on the stove."))
    assert (heated.heat_source, heated.vessel) == ("StoveBurner", "Pan")
    # naming the microwave as the one to use keeps it
    assert adapt(G(T.PICK_HEAT_THEN_PLACE, "Egg", "Plate"),
                 parse_environment("Use the microwave, not the stove.")).heat_source == "Microwave"


@pytest.mark.parametrize(("text", "presliced"), [
    ("The loaf of bread has already been cut.", {"Bread"}),
    ("Someone already chopped up the lettuce.", {"Lettuce"}),
    ("The potato was diced earlier and the pieces are on the counter.", {"Potato"}),
    ("The tomatoes are sliced.", {"Tomato"}),
    ("Slice the apple before you chill it.", set()),  # a slicing still to do
    ("The apple is on the counter.", set()),
])
def test_already_sliced(text, presliced):
    assert parse_environment(text).presliced == presliced


def test_an_object_already_sliced_is_used_without_the_knife():
    env = parse_environment("The tomato is already sliced.")
    goal = adapt(G(T.PICK_COOL_THEN_PLACE, "Tomato", "Plate", sliced=True, container="Fridge"), env)
    assert (goal.object, goal.sliced, goal.container) == ("TomatoSliced", False, None)
    assert [s.action for s in expand(goal)][:2] == ["Navigate", "Pickup"]
    apple = G(T.PICK_COOL_THEN_PLACE, "Apple", "Plate", sliced=True)
    assert adapt(apple, env) == apple  # another type is still sliced here


def test_the_named_lamp_missing_gives_the_other():
    assert adapt(G(T.LOOK_AT_OBJ_IN_LIGHT, "Book", toggle="FloorLamp"),
                 parse_environment("The floor lamp is broken.")).toggle == "DeskLamp"
    assert adapt(G(T.LOOK_AT_OBJ_IN_LIGHT, "Book"), parse_environment("No floor lamp in here.")).toggle == "DeskLamp"


def test_merge_keeps_every_kind_of_fact_and_absence_wins():
    env = merge(parse_environment("Use the stove."), parse_environment("The bread is already cut."),
                parse_environment("The stove is broken."))
    assert env == Environment(absent=frozenset({"StoveBurner"}), presliced=frozenset({"Bread"}))
