"""Property tests: any sequence of actions keeps the world consistent and never raises unexpectedly."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robogpt_shared.contracts.simulator import ACTIONS, NAV_ACTIONS, Action, ResetRequest
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.dataset import load_split

TRAJS = list(load_split("valid_seen"))[::50]


def _invariants(sim):
    world = sim.episode.world
    a = world.agent
    assert world.is_reachable(a.x, a.z) and -30 <= a.horizon <= 60 and a.rotation in (0, 90, 180, 270)
    for o in world.live():
        if o.parent is not None:
            assert o.object_id in world.objects[o.parent].children
        for c in o.children:
            assert world.objects[c].parent == o.object_id and not world.objects[c].removed
        assert o.object_id not in [x.object_id for x in world.ancestors(o)]  # no containment cycles
    if world.held is not None:
        assert world.objects[world.held].parent is None
    assert sim.failures <= sim.steps


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(traj=st.sampled_from(TRAJS), plan=st.lists(st.tuples(st.sampled_from(ACTIONS), st.integers(0, 10_000),
                                                             st.integers(0, 10_000)), max_size=40))
def test_random_action_sequences_keep_the_world_consistent(traj, plan):
    sim = BuiltinSimulator(render=False)
    sim.reset(options=ResetRequest(trajectory_id=traj, render=False))
    from robogpt_simulator.visibility import visibility

    successes = 0
    for name, i, j in plan:
        seen = [oid for oid, (v, _) in visibility(sim.episode.world).items() if v]
        ids = seen if seen and i % 3 else [o.object_id for o in sim.episode.world.live()]
        if name in NAV_ACTIONS or name == "Stop":
            action = Action(action=name)
        elif name == "PutObject":
            action = Action(action=name, receptacle_object_id=ids[i % len(ids)])
        else:
            action = Action(action=name, object_id=ids[j % len(ids)])
        result = sim.step(action)
        successes += result.action_success and name not in NAV_ACTIONS
        assert isinstance(result.action_success, bool) and 0.0 <= result.goal.goal_condition_fraction <= 1.0
        assert result.action_success or result.error_message
        _invariants(sim)
        if result.terminated or result.truncated:
            break


def test_interactions_on_visible_objects_do_succeed():
    """The property above is not vacuous: aiming at what is visible, pickups and puts succeed."""
    from robogpt_simulator.visibility import visibility

    from tests.simulator.conftest import make_traj

    sim = BuiltinSimulator(render=False)
    traj = make_traj(poses=[("Mug", (-1.60, 0.92, -1.50)), ("Apple", (-1.70, 0.96, -1.10))], agent=(-1.25, -1.5, 270, 30))
    sim.reset(options=ResetRequest(traj_data=traj, render=False))
    world = sim.episode.world
    done = []
    for k in range(80):
        seen = sorted(oid for oid, (v, _) in visibility(world).items() if v)
        if world.held is None:
            cands = [o for o in seen if world.objects[o].pickupable]
            action = Action(action="PickupObject", object_id=cands[0]) if cands else None
        else:
            cands = [o for o in seen if world.objects[o].receptacle and not world.objects[o].openable]
            action = Action(action="PutObject", receptacle_object_id=cands[k % len(cands)]) if cands else None
        action = action or Action(action=("RotateRight", "MoveAhead")[k % 2])
        r = sim.step(action)
        if r.action_success and action.action in ("PickupObject", "PutObject"):
            done.append(action.action)
        _invariants(sim)
        if r.truncated:
            break
    assert "PickupObject" in done and "PutObject" in done, done
