"""The rules an agent meets: visibility and reach, closed containers, accept rules, ALFRED's state changes."""

import pytest
from robogpt_shared.contracts.simulator import (
    Action,
    EpisodeNotStarted,
    EpisodeOver,
    InvalidAction,
    ResetRequest,
    UnknownObject,
)

from tests.simulator.conftest import make_traj

FRIDGE = "Fridge|-02.10|+00.00|+01.09"
MICROWAVE = "Microwave|-00.24|+01.69|-02.53"
BASIN = "Sink|-01.90|+00.97|-01.50|SinkBasin"
FAUCET = "Faucet|-02.07|+01.13|-01.51"
APPLE_IN_FRIDGE = "Apple|-02.10|+00.90|+01.09"


def act(name, oid=None, recep=None):
    return Action(action=name, object_id=oid, receptacle_object_id=recep)


def reset(sim, **kw):
    return sim.reset(options=ResetRequest(traj_data=make_traj(**kw), render=False))


def test_closed_fridge_hides_its_contents_until_opened(sim):
    obs = reset(sim, poses=[("Apple", (-2.10, 0.90, 1.09))], task_type="pick_cool_then_place_in_recep",
                params={"parent_target": "Fridge"})
    assert APPLE_IN_FRIDGE not in {o.object_id for o in obs.visible_objects}
    r = sim.step(act("PickupObject", APPLE_IN_FRIDGE))
    assert not r.action_success and "closed" in r.error_message
    assert sim.step(act("OpenObject", FRIDGE)).action_success
    r = sim.step(act("PickupObject", APPLE_IN_FRIDGE))
    assert r.action_success and r.observation.held_object == APPLE_IN_FRIDGE
    assert not sim.step(act("PickupObject", FRIDGE)).action_success  # hand full / not pickupable
    # cool = CloseObject on a fridge with the object inside (ALFRED's ThorEnv.update_states)
    assert sim.step(act("PutObject", APPLE_IN_FRIDGE, FRIDGE)).action_success
    assert sim.step(act("CloseObject", FRIDGE)).action_success
    state = {o.object_id: o for o in sim.state().objects}
    assert state[APPLE_IN_FRIDGE].is_cold and state[APPLE_IN_FRIDGE].parent_receptacle == FRIDGE
    assert not sim.step(act("CloseObject", FRIDGE)).action_success  # already closed
    goal = sim.goal_status()
    assert goal.success and goal.satisfied_conditions == goal.total_conditions == 3


def test_far_objects_are_out_of_reach(sim):
    reset(sim, poses=[("Apple", (-1.87, 0.95, -1.21))])
    r = sim.step(act("PickupObject", "Apple|-01.87|+00.95|-01.21"))
    assert not r.action_success and "not visible" in r.error_message
    assert r.failures == 1 and r.steps == 1


def test_objects_behind_the_agent_are_not_visible(sim):
    reset(sim, poses=[("Apple", (-2.10, 0.90, 1.09))], agent=(-1.0, 1.0, 90, 0))  # back to the fridge
    r = sim.step(act("OpenObject", FRIDGE))
    assert not r.action_success and "not visible" in r.error_message


def test_put_needs_open_receptacle_and_accepting_type(sim):
    reset(sim, poses=[("Apple", (-0.30, 0.92, -2.30))], agent=(-0.25, -1.75, 180, 30))
    assert sim.step(act("PickupObject", "Apple|-00.30|+00.92|-02.30")).action_success
    for _ in range(4):
        sim.step(act("LookUp"))
    r = sim.step(act("PutObject", "Apple|-00.30|+00.92|-02.30", MICROWAVE))
    assert not r.action_success and "closed" in r.error_message
    assert sim.step(act("OpenObject", MICROWAVE)).action_success
    assert sim.step(act("PutObject", "Apple|-00.30|+00.92|-02.30", MICROWAVE)).action_success
    assert sim.step(act("CloseObject", MICROWAVE)).action_success
    assert sim.step(act("ToggleObjectOn", MICROWAVE)).action_success
    state = {o.object_id: o for o in sim.state().objects}
    assert state["Apple|-00.30|+00.92|-02.30"].is_hot


def test_faucet_cleans_what_the_nearest_basin_holds(sim):
    reset(sim, poses=[("Mug", (-1.60, 0.92, -1.50))], agent=(-1.25, -1.5, 270, 30))
    mug = "Mug|-01.60|+00.92|-01.50"
    assert sim.step(act("PickupObject", mug)).action_success
    assert sim.step(act("PutObject", mug, BASIN)).action_success
    assert sim.step(act("ToggleObjectOn", FAUCET)).action_success
    assert not sim.step(act("ToggleObjectOn", FAUCET)).action_success  # already on
    state = {o.object_id: o for o in sim.state().objects}
    assert state[mug].is_clean and state[mug].parent_receptacle == BASIN


def test_slice_needs_a_knife_and_makes_pieces(sim):
    apple, knife = "Apple|-01.70|+00.96|-01.10", "Knife|-01.60|+00.96|-01.30"
    reset(sim, poses=[("Apple", (-1.70, 0.96, -1.10)), ("Knife", (-1.60, 0.96, -1.30))], agent=(-1.25, -1.25, 270, 30),
          params={"object_target": "Apple", "parent_target": "CounterTop", "object_sliced": True})
    r = sim.step(act("SliceObject", apple))
    assert not r.action_success and "Knife" in r.error_message
    assert sim.step(act("PickupObject", knife)).action_success
    assert sim.step(act("SliceObject", apple)).action_success
    ids = {o.object_id for o in sim.state().objects}
    assert apple not in ids and f"{apple}|AppleSliced_0" in ids
    with pytest.raises(UnknownObject):
        sim.step(act("PickupObject", apple))  # the whole apple is gone


def test_navigation_limits(sim):
    reset(sim)
    assert sim.step(act("LookUp")).action_success and sim.step(act("LookUp")).action_success
    r = sim.step(act("LookUp"))
    assert not r.action_success and r.observation.pose.horizon == -30
    world = sim.episode.world
    blocked = next(rot for rot in (0, 90, 180, 270) if not world.is_reachable(
        world.agent.x + 0.25 * {90: 1, 270: -1}.get(rot, 0), world.agent.z + 0.25 * {0: 1, 180: -1}.get(rot, 0)))
    world.agent.rotation = blocked
    r = sim.step(act("MoveAhead"))
    assert not r.action_success and "blocked" in r.error_message


def test_bad_input_leaves_state_intact(sim):
    with pytest.raises(EpisodeNotStarted):
        sim.step(act("MoveAhead"))
    reset(sim, poses=[("Apple", (-2.10, 0.90, 1.09))])
    before = sim.state()
    for bad in (act("Fly"), act("MoveAhead", FRIDGE), act("PickupObject"), act("OpenObject", FRIDGE, FRIDGE),
                Action(action="PickupObject", object_id=FRIDGE, mask="abc")):
        with pytest.raises(InvalidAction):
            sim.step(bad)
    with pytest.raises(UnknownObject):
        sim.step(act("PickupObject", "Apple|+09.00|+09.00|+09.00"))
    assert sim.state() == before


def test_ten_failures_truncate_then_episode_over(sim):
    reset(sim, poses=[("Apple", (-1.87, 0.95, -1.21))])
    for i in range(10):
        r = sim.step(act("PickupObject", "Apple|-01.87|+00.95|-01.21"))
    assert r.truncated and not r.terminated and r.failures == 10
    with pytest.raises(EpisodeOver):
        sim.step(act("MoveAhead"))


def test_stop_terminates(sim):
    reset(sim)
    r = sim.step(act("Stop"))
    assert r.terminated and not r.truncated and r.action_success


def test_a_bad_reset_keeps_the_running_episode(sim):
    from robogpt_shared.contracts.simulator import CorruptTrajectory, UnknownScene, UnknownTrajectory

    reset(sim, poses=[("Apple", (-2.10, 0.90, 1.09))])
    sim.step(act("RotateLeft"))
    before = sim.state()
    for bad, exc in ((ResetRequest(traj_data={"scene": {}}), CorruptTrajectory),
                     (ResetRequest(traj_data=make_traj(floor_plan="FloorPlan0")), UnknownScene),
                     (ResetRequest(trajectory_id="valid_seen/none/none"), UnknownTrajectory)):
        with pytest.raises(exc):
            sim.reset(options=bad)
    assert sim.state() == before and sim.step(act("RotateRight")).steps == 2
