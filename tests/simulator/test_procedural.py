"""Procedural episodes (hidden objects, N objects, missing appliances, compound) and their goals."""

import pytest
from robogpt_shared.contracts.simulator import (
    Action,
    InvalidProceduralSpec,
    ProceduralSpec,
    ResetRequest,
    UnknownScene,
)
from robogpt_simulator import dynamics
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.procedural import build_procedural
from robogpt_simulator.visibility import is_visible
from robogpt_simulator.world import place_on

HIDDEN = ProceduralSpec(kind="hidden_in_container", floor_plan="FloorPlan1", object_type="Apple", container_type="Fridge")


def face(world, obj):
    """Put the agent somewhere it sees `obj` (a test shortcut for navigation)."""
    a = world.agent
    for cell in sorted(world.floor_plan.reachable):
        for rot in (0, 90, 180, 270):
            for hor in (30, 0, 45, 60, -30):
                a.x, a.z, a.rotation, a.horizon = cell[0] * 0.25, cell[1] * 0.25, rot, hor
                if is_visible(world, obj):
                    return
    raise AssertionError(f"nowhere to see {obj.object_id}")


def _sim(spec, seed=0):
    sim = BuiltinSimulator(render=False)
    sim.reset(seed=seed, options=ResetRequest(procedural=spec, render=False))
    return sim


def test_hidden_object_must_be_fetched_from_the_closed_container():
    sim = _sim(HIDDEN)
    world = sim.episode.world
    apple = next(o for o in world.live() if o.object_type == "Apple")
    fridge = world.objects[apple.parent]
    assert fridge.object_type == "Fridge" and world.enclosed(apple) and not fridge.is_open
    assert sim.info.goal.kind == "fetch_from_container" and not sim.goal_status().success
    face(world, fridge)
    assert not sim.step(Action(action="PickupObject", object_id=apple.object_id)).action_success
    assert sim.step(Action(action="OpenObject", object_id=fridge.object_id)).action_success
    face(world, apple)
    r = sim.step(Action(action="PickupObject", object_id=apple.object_id))
    assert r.action_success and r.goal.success and r.goal.goal_condition_fraction == 1.0


def test_procedural_is_deterministic_for_a_seed():
    a, b = build_procedural(HIDDEN, 5), build_procedural(HIDDEN, 5)
    pos = lambda e: sorted((o.object_id, o.parent) for o in e.world.live())
    assert pos(a) == pos(b)
    assert (a.world.agent.x, a.world.agent.z) == (b.world.agent.x, b.world.agent.z)
    c = build_procedural(HIDDEN, 6)
    assert pos(a) != pos(c) or (a.world.agent.x, a.world.agent.z) != (c.world.agent.x, c.world.agent.z)


def test_n_objects_goal_counts_instances_in_one_receptacle():
    spec = ProceduralSpec(kind="n_objects", floor_plan="FloorPlan301", object_type="Book", parent_type="Bed", count=4)
    sim = _sim(spec, 1)
    world = sim.episode.world
    books = [o for o in world.live() if o.object_type == "Book"]
    bed = next(o for o in world.live() if o.object_type == "Bed")
    assert len(books) == 4 and not any(b.parent == bed.object_id for b in books)
    for k, book in enumerate(books):
        place_on(world, book, bed)
        status = sim.goal_status()
        assert status.satisfied_conditions == k + 1 and status.total_conditions == 4
    assert status.success


def test_no_microwave_heat_on_the_stove():
    spec = ProceduralSpec(kind="no_appliance", floor_plan="FloorPlan1", remove_type=["Microwave"],
                          task_type="pick_heat_then_place_in_recep", object_type="Potato", parent_type="CounterTop")
    sim = _sim(spec, 2)
    world = sim.episode.world
    assert not any(o.object_type == "Microwave" for o in world.live())
    knob = next(o for o in world.live() if o.object_type == "StoveKnob")
    burner = world.nearest_of_type("StoveBurner", knob.position)
    pot = next(o for o in world.live() if o.object_type in ("Pot", "Pan"))
    potato = next(o for o in world.live() if o.object_type == "Potato")
    place_on(world, pot, burner)
    place_on(world, potato, pot)
    face(world, knob)
    assert dynamics.set_toggle(world, knob, True) == (True, "")
    assert potato.object_id in world.heated and pot.object_id in world.heated
    counter = next(o for o in world.live() if o.object_type == "CounterTop")
    place_on(world, potato, counter)
    assert sim.goal_status().success


def test_compound_goal_sums_its_parts():
    spec = ProceduralSpec(kind="compound", floor_plan="FloorPlan1", parts=[
        HIDDEN, ProceduralSpec(kind="n_objects", floor_plan="FloorPlan1", object_type="Mug", parent_type="CounterTop", count=3)])
    sim = _sim(spec)
    goal = sim.info.goal
    assert goal.kind == "compound" and [p.kind for p in goal.parts] == ["fetch_from_container", "n_in_receptacle"]
    assert sim.goal_status().total_conditions == 4
    assert "Then" in sim.info.goal_text


@pytest.mark.parametrize("spec, exc", [
    (ProceduralSpec(kind="hidden_in_container", floor_plan="FloorPlan999", object_type="Apple", container_type="Fridge"), UnknownScene),
    (ProceduralSpec(kind="hidden_in_container", floor_plan="FloorPlan301", object_type="Apple", container_type="Fridge"), InvalidProceduralSpec),
    (ProceduralSpec(kind="hidden_in_container", floor_plan="FloorPlan1", object_type="Unicorn", container_type="Fridge"), InvalidProceduralSpec),
    (ProceduralSpec(kind="n_objects", floor_plan="FloorPlan1", object_type="Mug", parent_type="CounterTop", count=2), InvalidProceduralSpec),
    (ProceduralSpec(kind="compound", floor_plan="FloorPlan1"), InvalidProceduralSpec),
    (ProceduralSpec(kind="no_appliance", floor_plan="FloorPlan1", task_type="juggle", object_type="Apple"), InvalidProceduralSpec),
])
def test_bad_specs(spec, exc):
    with pytest.raises(exc):
        build_procedural(spec, 0)


def test_procedural_reset_over_http():
    from fastapi.testclient import TestClient
    from robogpt_simulator.main import create_app

    with TestClient(create_app()) as client:
        r = client.post("/episodes", json={"procedural": HIDDEN.model_dump(), "seed": 3, "render": False})
        assert r.status_code == 201 and r.json()["goal"]["kind"] == "fetch_from_container"
        assert r.json()["expert_path_length"] is None
        bad = client.post("/episodes", json={"procedural": {**HIDDEN.model_dump(), "container_type": "Toaster"}})
        assert bad.status_code == 422 and bad.json()["error"]["code"] == "invalid_procedural_spec"
        png = client.get(f"/episodes/{r.json()['episode_id']}/topdown.png")
        assert png.status_code == 200 and png.headers["content-type"] == "image/png"
