"""ALFRED's goal conditions (env/tasks.py) on hand-built states: partial credit, sliced, quirks."""

import pytest
from robogpt_shared.contracts.simulator import GoalSpec, ResetRequest
from robogpt_simulator import goals
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.world import new_object, place_on

from tests.simulator.conftest import make_traj

COUNTER = "CounterTop|-01.87|+00.95|-01.21"
FRIDGE = "Fridge|-02.10|+00.00|+01.09"


def _world(*poses):
    sim = BuiltinSimulator(render=False)
    sim.reset(options=ResetRequest(traj_data=make_traj(poses=list(poses)), render=False))
    return sim.episode.world


def score(world, **goal):
    return goals.check(world, GoalSpec(kind="alfred", **goal), lambda o: True)


@pytest.mark.parametrize("task", ["pick_heat_then_place_in_recep", "pick_cool_then_place_in_recep",
                                  "pick_clean_then_place_in_recep"])
def test_state_change_tasks_give_partial_credit(task):
    world = _world(("Apple", (-1.0, 0.9, -2.3)))
    apple = next(o for o in world.live() if o.object_type == "Apple")
    state = {"pick_heat_then_place_in_recep": world.heated, "pick_cool_then_place_in_recep": world.cooled,
             "pick_clean_then_place_in_recep": world.cleaned}[task]
    g = {"task_type": task, "object_type": "Apple", "parent_type": "CounterTop"}
    before = score(world, **g)
    place_on(world, apple, world.objects[COUNTER])
    assert before[1] == 3 and score(world, **g) == (1, 3)
    state.add(apple.object_id)
    assert score(world, **g) == (3, 3)


def test_sliced_variant_needs_a_slice_and_matches_ids_by_substring():
    world = _world(("Apple", (-1.0, 0.9, -2.3)))
    apple = next(o for o in world.live() if o.object_type == "Apple")
    g = {"task_type": "pick_and_place_simple", "object_type": "Apple", "parent_type": "CounterTop", "sliced": True}
    place_on(world, apple, world.objects[COUNTER])
    assert score(world, **g) == (0, 2)  # the whole apple is not "AppleSliced"
    piece = new_object("AppleSliced", apple.position, fixed=False, object_id=f"{apple.object_id}|AppleSliced_0")
    world.add(piece)
    assert score(world, **g) == (1, 2)
    place_on(world, piece, world.objects[COUNTER])
    assert score(world, **g) == (2, 2)
    # ALFRED's quirk: a plain "Apple" target also matches the slice's id
    assert score(world, task_type="pick_and_place_simple", object_type="Apple", parent_type="CounterTop") == (1, 1)


def test_two_objects_need_both_in_the_same_receptacle():
    world = _world(("Mug", (-1.0, 0.9, -2.3)), ("Mug", (-1.2, 0.9, -2.3)))
    mugs = [o for o in world.live() if o.object_type == "Mug"]
    g = {"task_type": "pick_two_obj_and_place", "object_type": "Mug", "parent_type": "CounterTop"}
    counters = [o for o in world.live() if o.object_type == "CounterTop"]
    place_on(world, mugs[0], counters[0])
    place_on(world, mugs[1], counters[1])
    assert score(world, **g) == (1, 2)
    place_on(world, mugs[1], counters[0])
    assert score(world, **g) == (2, 2)


def test_movable_receptacle_and_light_tasks():
    world = _world(("Apple", (-1.0, 0.9, -2.3)), ("Plate", (-1.3, 0.9, -2.3)))
    apple = next(o for o in world.live() if o.object_type == "Apple")
    plate = next(o for o in world.live() if o.object_type == "Plate")
    g = {"task_type": "pick_and_place_with_movable_recep", "object_type": "Apple", "mrecep_type": "Plate",
             "parent_type": "Fridge"}
    place_on(world, apple, plate)
    assert score(world, **g) == (1, 3)
    place_on(world, plate, world.objects[FRIDGE])
    assert score(world, **g) == (3, 3)
    lamp = new_object("DeskLamp", (-1.0, 0.9, -2.0), fixed=True)
    world.add(lamp)
    light = {"task_type": "look_at_obj_in_light", "object_type": "Apple", "toggle_type": "DeskLamp"}
    world.detach(apple)
    world.held = apple.object_id
    assert score(world, **light) == (1, 2)
    lamp.is_toggled = True
    assert score(world, **light) == (2, 2)
    assert goals.check(world, GoalSpec(kind="alfred", **light), lambda o: False) == (1, 2)  # lamp must be seen
