"""Property tests: any sequence of actions keeps the world consistent and never raises unexpectedly."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robogpt_shared.contracts.simulator import ACTIONS, NAV_ACTIONS, Action, ResetRequest
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_shared.alfred import load_split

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


def _paths(obj, prefix=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list) and obj:
        yield prefix + (0,)
        yield from _paths(obj[0], prefix + (0,))


_SMALL = list(load_split("valid_seen").values())[3]
_PATHS = list(_paths({k: v for k, v in _SMALL.items() if k != "turk_annotations"}))
_JUNK = st.one_of(st.none(), st.integers(-5, 5), st.floats(allow_nan=True), st.text(max_size=5),
                  st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(path=st.sampled_from(_PATHS), junk=_JUNK, delete=st.booleans())
def test_corrupted_traj_data_is_a_4xx_or_a_valid_episode(path, junk, delete):
    import copy

    from robogpt_shared.kit.errors import ServiceError

    traj = copy.deepcopy(_SMALL)
    node = traj
    for key in path[:-1]:
        node = node[key]
    if delete and isinstance(node, dict):
        del node[path[-1]]
    else:
        node[path[-1]] = junk
    sim = BuiltinSimulator(render=False)
    try:
        sim.reset(options=ResetRequest(traj_data=traj, render=False))
    except ServiceError as exc:
        assert 400 <= exc.status < 500 and exc.code != "internal_error"
        return
    _invariants(sim)
    sim.step(Action(action="RotateLeft"))


def test_replay_reports_corrupt_actions_instead_of_crashing():
    import copy

    from robogpt_simulator.replay import replay

    traj = copy.deepcopy(_SMALL)
    traj["plan"]["low_actions"][0]["api_action"] = {"action": "PickupObject", "objectId": 5}
    result = replay(traj)
    assert not result.success and result.cause == "corrupt_action"
