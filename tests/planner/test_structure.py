"""The structure reader (model/structure.py): each mechanism on sentences of its own (none from
the hand-written sets), and the robo backend's use of it (refuse rather than invent)."""

from __future__ import annotations

import pytest
from robogpt_shared.plan import Goal, TaskType, expand_all

from robogpt_planner.model.structure import named_types, read_structure

T = TaskType


def one(text: str) -> list[Goal]:
    goals = read_structure(text)
    assert goals is not None, text
    return goals


def test_coordination_gives_each_entity_its_own_destination():
    goals = one("The pillow goes on the bed and the watch in the safe.")
    assert [(g.object, g.parent) for g in goals] == [("Pillow", "Bed"), ("Watch", "Safe")]
    assert all(g.task_type is T.PICK_AND_PLACE_SIMPLE for g in goals)


def test_a_list_waits_for_the_destination_that_follows_it():
    goals = one("The spoon, the fork and the ladle all belong in the drawer, and the kettle on the stove.")
    assert [(g.object, g.parent) for g in goals] == [
        ("Spoon", "Drawer"), ("Fork", "Drawer"), ("Ladle", "Drawer"), ("Kettle", "StoveBurner")]


def test_a_verbless_list_item_inherits_the_treatment_before_it():
    goals = one("Rinse the mug, the cup and the bowl, then put all three on the counter.")
    assert [(g.task_type, g.object, g.parent) for g in goals] == [
        (T.PICK_CLEAN_THEN_PLACE, x, "CounterTop") for x in ("Mug", "Cup", "Bowl")]


def test_anaphora_carries_the_object_to_the_next_segment():
    (g,) = one("Grab a potato, microwave it, and then leave it on the counter.")
    assert (g.task_type, g.object, g.parent) == (T.PICK_HEAT_THEN_PLACE, "Potato", "CounterTop")


@pytest.mark.parametrize(("text", "count"), [
    ("Carry three candles to the dresser.", 3),
    ("Move both vases onto the shelf.", 2),
    ("Put one remote on the sofa and then another one.", 2),
    ("Set two spoons and then a third one in the drawer.", 3),
])
def test_quantity(text, count):
    (g,) = one(text)
    assert g.repeats == count


def test_both_before_two_names_is_a_list_not_a_count():
    goals = one("Both the watch and the keys go in the box.")
    assert [(g.object, g.repeats) for g in goals] == [("Watch", 1), ("KeyChain", 1)]


def test_the_same_with_another_object_copies_the_frame():
    goals = one("Heat a mug and set it on the desk, then do the same with a cup.")
    assert [(g.task_type, g.object, g.parent) for g in goals] == [
        (T.PICK_HEAT_THEN_PLACE, "Mug", "Desk"), (T.PICK_HEAT_THEN_PLACE, "Cup", "Desk")]


@pytest.mark.parametrize(("text", "container"), [
    ("My keys are in the drawer. Put them on the table.", "Drawer"),
    ("There's a bottle of wine in the fridge; set it on the counter.", "Fridge"),
    ("Take the pencil out of the box and lay it on the desk.", "Box"),
    ("Open the cabinet, take out the soap bar and put it on the shelf.", "Cabinet"),
])
def test_a_container_named_as_the_source_is_opened_first(text, container):
    (g,) = one(text)
    assert g.container == container
    steps = [(s.action, s.object) for s in expand_all([g])]
    assert steps[:2] == [("Navigate", container), ("Open", container)]


@pytest.mark.parametrize(("text", "obj", "container", "parent"), [
    # "from" before a static preposition
    ("Take the egg from inside the microwave and put it in the bowl.", "Egg", "Microwave", "Bowl"),
    # a participle or a passive before the preposition, with no copula or with one
    ("Move the spoon kept in the drawer over to the counter.", "Spoon", "Drawer", "CounterTop"),
    ("The cup was put away in the cabinet. I need it on the table.", "Cup", "Cabinet", "DiningTable"),
    ("The pen might be in the drawer. Put it on the desk.", "Pen", "Drawer", "Desk"),
    # a fetching verb before "in"
    ("Find the statue in the box and set it on the shelf.", "Statue", "Box", "Shelf"),
    # a search verb, the container, "for" and the object
    ("Search the cabinet for a plate and leave it on the counter.", "Plate", "Cabinet", "CounterTop"),
    # statements of where the object is
    ("There might be an apple in the fridge. Put it in the sink.", "Apple", "Fridge", "SinkBasin"),
    ("Somebody left a mug in the microwave. Put it in the sink.", "Mug", "Microwave", "SinkBasin"),
    ("You'll find a phone in the safe; lay it on the bed.", "CellPhone", "Safe", "Bed"),
    # the first of two places, when a "to" or "onto" follows, or when no verb comes before the object
    ("book in drawer -> bed", "Book", "Drawer", "Bed"),
    ("The tomato in the fridge goes in the trash.", "Tomato", "Fridge", "GarbageCan"),
    # a segment with the source alone
    ("From the drawer: the keys. To the sofa.", "KeyChain", "Drawer", "Sofa"),
])
def test_more_ways_of_saying_where_the_object_is(text, obj, container, parent):
    (g,) = one(text)
    assert (g.object, g.container, g.parent) == (obj, container, parent)


@pytest.mark.parametrize(("text", "obj", "parent"), [
    ("Take the bowl on the table and put it in the cabinet.", "Bowl", "Cabinet"),  # no closed container
    ("Put the mug in the coffee machine next to the sink.", "Mug", "CoffeeMachine"),  # "next to": a place
    ("Throw the apple away.", "Apple", "GarbageCan"),
    ("toss it out: the newspaper", "Newspaper", "GarbageCan"),
])
def test_places_that_are_no_sources(text, obj, parent):
    goals = read_structure(text)
    if goals is not None:  # the decoder may read it instead; a reading must be this one
        (g,) = goals
        assert (g.object, g.container, g.parent) == (obj, None, parent)


def test_a_place_beside_the_source_says_where_the_source_is():
    (g,) = one("Grab the spoon from the drawer by the stove and put it in the sink.")
    assert (g.task_type, g.container, g.parent) == (T.PICK_AND_PLACE_SIMPLE, "Drawer", "SinkBasin")
    (g,) = one("Put the apple from the counter inside the fridge.")  # "inside" after a source: the destination
    assert g.parent == "Fridge"


def test_the_basin_of_a_treatment_gives_way_to_a_later_destination():
    (g,) = one("Put the cup in the sink and rinse it. After that put it back on the shelf.")
    assert (g.task_type, g.parent) == (T.PICK_CLEAN_THEN_PLACE, "Shelf")


def test_a_knife_picked_up_to_slice_or_put_down_is_the_tool():
    (g,) = one("Grab the knife. Chop the tomato. Put the knife down and put a slice in the bowl.")
    assert (g.object, g.sliced, g.parent) == ("Tomato", True, "Bowl")
    goals = one("Cut an apple and put a slice on the plate, then rinse the knife and put it in the drawer.")
    assert [(g.object, g.parent) for g in goals] == [("Apple", "Plate"), ("Knife", "Drawer")]  # a goal of its own


def test_the_fridge_as_a_noun_is_no_cooling():
    (g,) = one("Take the lettuce out of the refrigerator and put it on the counter.")
    assert (g.task_type, g.container, g.parent) == (T.PICK_AND_PLACE_SIMPLE, "Fridge", "CounterTop")


def test_someone_left_is_no_place_beside():
    (g,) = one("Someone left the bread in the microwave. Put it on the counter.")
    assert (g.object, g.container, g.parent) == ("Bread", "Microwave", "CounterTop")


def test_a_placement_into_an_appliance_is_not_a_treatment():
    (g,) = one("Leave the tomato in the fridge.")
    assert (g.task_type, g.parent) == (T.PICK_AND_PLACE_SIMPLE, "Fridge")


def test_an_object_moved_on_from_an_appliance_was_treated_there():
    (g,) = one("Let the potato sit in the microwave for a bit; after that it goes on the counter.")
    assert (g.task_type, g.parent) == (T.PICK_HEAT_THEN_PLACE, "CounterTop")


@pytest.mark.parametrize(("text", "check"), [
    ("The microwave is broken. Warm a potato and put it on the plate.",
     lambda g: g.heat_source == "StoveBurner" and g.vessel == "Pan"),
    ("Our microwave is dead, so heat the egg in a saucepan and put it in the bowl.",
     lambda g: g.heat_source == "StoveBurner" and g.vessel == "Pot"),
    ("The sink is out of order. Wash the cloth and drop it in the hamper.",
     lambda g: g.basin == "BathtubBasin"),
    ("The sink is clogged, so use the tub: rinse the cloth and drop it in the hamper.",
     lambda g: g.basin == "BathtubBasin"),
    ("The desk lamp has no bulb. Study the book under a lamp.", lambda g: g.toggle == "FloorLamp"),
    ("The bread was sliced already. Toast one piece in the toaster.",
     lambda g: g.object == "BreadSliced" and not g.sliced),
])
def test_environment_statements_constrain_the_expansion(text, check):
    """The statements are read by the shared `parse_environment`, as every backend reads them."""
    (g,) = one(text)
    assert check(g), g


def test_a_neutral_statement_changes_nothing():
    (g,) = one("The window is open. Put the plate in the cabinet.")
    assert (g.task_type, g.object, g.parent, g.container) == (T.PICK_AND_PLACE_SIMPLE, "Plate", "Cabinet", None)


@pytest.mark.parametrize("verb", ["chop", "dice", "halve", "cut up"])
def test_everyday_slicing_verbs(verb):
    (g,) = one(f"{verb.capitalize()} a tomato and put a piece on the plate.")
    assert (g.object, g.sliced, g.parent) == ("Tomato", True, "Plate")


def test_movable_receptacle_from_two_placements():
    (g,) = one("Drop the pen into a mug and bring the mug to the shelf.")
    assert (g.task_type, g.object, g.mrecep, g.parent) == (T.PICK_AND_PLACE_WITH_MOVABLE_RECEP, "Pen", "Mug", "Shelf")


def test_an_entity_without_a_destination_is_no_reading():
    assert read_structure("Pick up the apple and the pear.") is None
    assert read_structure("Hello there") is None


def test_named_types():
    assert {"Apple", "AppleSliced", "Fridge"} <= named_types("a slice of apple in the fridge")


# --- the robo backend's decision (no weights needed: the decoder's reading is given) -----------

def _decoded(goals):
    from robogpt_planner.model.predictor import Prediction

    return Prediction(goals, expand_all(goals), -1.0)


def test_the_structure_replaces_a_reading_that_dropped_a_goal():
    from robogpt_planner.backends.robo import _settled

    text = "The pillow goes on the bed and the watch in the safe."
    pred = _decoded([Goal(T.PICK_AND_PLACE_SIMPLE, "Pillow", "Safe")])
    assert [g.object for g in _settled(text, None, pred).goals] == ["Pillow", "Watch"]


def test_two_treated_objects_are_no_plain_alfred_goal():
    from robogpt_planner.backends.robo import _settled

    text = "Chill two apples and put both on the counter."
    pred = _decoded([Goal(T.PICK_AND_PLACE_SIMPLE, "Apple", "CounterTop", count=2)])
    (g,) = _settled(text, None, pred).goals
    assert (g.task_type, g.object, g.repeats) == (T.PICK_COOL_THEN_PLACE, "Apple", 2)


def test_one_plain_goal_keeps_the_decoders_reading():
    from robogpt_planner.backends.robo import _settled

    pred = _decoded([Goal(T.PICK_COOL_THEN_PLACE, "Apple", "DiningTable")])
    assert _settled("Put a chilled apple on the table.", None, pred) is pred


def test_a_goal_the_text_does_not_name_is_refused():
    from robogpt_shared.contracts.planner import UnplannableInstruction

    from robogpt_planner.backends.robo import _settled

    text = "Wash the pan, and the bowl too, thanks."  # the bowl has no destination: no structure reading
    pred = _decoded([Goal(T.PICK_CLEAN_THEN_PLACE, "Pan", "StoveBurner"), Goal(T.PICK_AND_PLACE_SIMPLE, "Candle", "Shelf")])
    if read_structure(text) is not None:
        pytest.skip("the structure reads this text; the refusal path needs one it does not")
    with pytest.raises(UnplannableInstruction) as err:
        _settled(text, None, pred)
    assert err.value.status == 422
    assert err.value.detail["reason"] == "unsupported_goal"
    assert err.value.detail["objects"] == ["Candle"]


def test_no_valid_plan_and_no_structure_is_refused_with_a_reason():
    from robogpt_shared.contracts.planner import UnplannableInstruction

    from robogpt_planner.backends.robo import _settled
    from robogpt_planner.model.constrained_decode import NoValidPlan

    with pytest.raises(UnplannableInstruction) as err:
        _settled("Pick up the apple and the pear.", None, NoValidPlan("nothing"))
    assert err.value.detail["reason"] == "no_valid_plan"


def test_two_objects_to_one_place_are_two_goals():
    from robogpt_planner.backends.robo import _settled

    pred = _decoded([Goal(T.PICK_AND_PLACE_SIMPLE, "Fork", "Drawer")])
    goals = _settled("The spoon goes in the drawer; the fork too.", None, pred).goals
    assert [(g.object, g.parent) for g in goals] == [("Spoon", "Drawer"), ("Fork", "Drawer")]


@pytest.mark.parametrize("text", ["Put a bowl and a spoon in the sink.", "place a knife with a tomato in a pan"])
def test_alfreds_one_object_in_another_stays_the_decoders(text):
    """ALFRED's annotators name a movable receptacle and what it carries ("a bowl and a spoon": the
    spoon in the bowl), or the knife that slices ("a knife with a tomato"): one goal, as decoded."""
    from robogpt_planner.backends.robo import _settled

    pred = _decoded([Goal(T.PICK_AND_PLACE_WITH_MOVABLE_RECEP, "Spoon", "SinkBasin", mrecep="Bowl")])
    assert _settled(text, None, pred) is pred


@pytest.mark.parametrize(("text", "decoded", "check"), [
    ("The floor lamp is broken. Look at the book under a lamp.",
     Goal(T.LOOK_AT_OBJ_IN_LIGHT, "Book", toggle="FloorLamp"), lambda g: g.toggle == "DeskLamp"),
    ("The microwave is broken. Heat the egg and put it on the plate.",
     Goal(T.PICK_HEAT_THEN_PLACE, "Egg", "Plate"), lambda g: g.heat_source == "StoveBurner"),
    ("The sink is blocked. Rinse the cloth and put it on the counter.",
     Goal(T.PICK_CLEAN_THEN_PLACE, "Cloth", "CounterTop"), lambda g: g.basin == "BathtubBasin"),
])
def test_the_rooms_statements_apply_to_the_decoders_goals(text, decoded, check):
    from robogpt_planner.backends.robo import _settled

    (g,) = _settled(text, None, _decoded([decoded])).goals
    assert check(g), g


def test_a_statement_goes_on_after_a_comma():
    """"no microwave, just the stove and a pot": the pot is the vessel, not a thing to move."""
    (g,) = one("We have no microwave, only the stove and a pot. Heat the egg and put it in the bowl.")
    assert (g.object, g.parent, g.heat_source, g.vessel) == ("Egg", "Bowl", "StoveBurner", "Pot")


def test_a_treatment_nobody_asked_for_after_a_statement_is_dropped():
    from robogpt_planner.backends.robo import _settled

    text = "The curtains are open and it is a nice day. Put the mug in the sink."
    pred = _decoded([Goal(T.PICK_HEAT_THEN_PLACE, "Mug", "SinkBasin")])
    (g,) = _settled(text, None, pred).goals
    assert (g.task_type, g.object, g.parent) == (T.PICK_AND_PLACE_SIMPLE, "Mug", "SinkBasin")
    # one sentence: ALFRED's one-line goals leave treatments unsaid, and the decoder has learnt them
    one_line = _decoded([Goal(T.PICK_CLEAN_THEN_PLACE, "DishSponge", "CounterTop")])
    assert _settled("Put a wet sponge on the counter.", None, one_line) is one_line


def test_after_a_placing_verb_the_first_place_is_where_it_goes():
    """"put the mug in the microwave, then over to the coffee maker": the microwave is a placement
    (a treatment, as the object moves on), not where the mug is; "move the pot in the sink to the
    stove" says which pot."""
    goals = read_structure("Put the mug in the microwave and then over to the coffee maker.")
    assert goals is None or goals[0].container is None
    (g,) = one("Move the pot in the sink to the stove.")
    assert (g.object, g.parent) == ("Pot", "StoveBurner")
