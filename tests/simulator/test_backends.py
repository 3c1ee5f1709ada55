"""Every backend passes the same conformance check; the AI2-THOR adapter runs on a fake controller."""

import pytest
from robogpt_shared.contracts.simulator import Action, InvalidReset, ProceduralSpec, ResetRequest
from robogpt_shared.kit.errors import Unavailable
from robogpt_simulator.backends.base import Simulator
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.backends.thor import ThorSimulator, default_controller
from robogpt_simulator.conformance import assert_conforms, run_conformance
from robogpt_shared.alfred import load_split
from robogpt_simulator.replay import to_action

from tests.simulator.fake_thor import FakeController

TRAJ = "valid_seen/pick_two_obj_and_place-KeyChain-None-Sofa-202/trial_T20190908_102840_789300"
BACKENDS = {
    "builtin": lambda: BuiltinSimulator(),
    "ai2thor-fake": lambda: ThorSimulator(controller_factory=FakeController),
}


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_backend_conforms(backend):
    make = BACKENDS[backend]
    assert isinstance(make(), Simulator)
    checks = run_conformance(make, ResetRequest(trajectory_id=TRAJ, render=True))
    assert len(checks) == 9
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    assert_conforms(make, ResetRequest(trajectory_id=TRAJ, render=True))


def test_conformance_catches_a_broken_backend():
    class NoTruncation(BuiltinSimulator):
        def step(self, action):
            result = super().step(action)
            self.failures = 0  # forgets failures: never truncates
            return result.model_copy(update={"failures": 0, "truncated": False})

    failed = {c.name for c in run_conformance(NoTruncation, ResetRequest(trajectory_id=TRAJ, render=False)) if not c.ok}
    # all three read the failure count
    assert failed == {"truncation_and_episode_over", "failed_action_is_data", "truncation_at_reset_limits"}


def test_procedural_episodes_conform_on_builtin():
    spec = ProceduralSpec(kind="hidden_in_container", floor_plan="FloorPlan1", object_type="Apple", container_type="Fridge")
    assert_conforms(BuiltinSimulator, ResetRequest(procedural=spec, render=False))


def test_thor_adapter_restores_the_scene_like_alfred_and_replays_the_expert():
    traj = load_split("valid_seen")[TRAJ]
    fake = {}

    def factory(w, h):
        fake["c"] = FakeController(w, h)
        return fake["c"]

    sim = ThorSimulator(controller_factory=factory)
    sim.reset(options=ResetRequest(trajectory_id=TRAJ, render=False))
    calls = [c["action"] for c in fake["c"].calls]
    assert calls == ["Initialize", "SetObjectPoses", "SetObjectToggles", "TeleportFull"]
    assert fake["c"].calls[0]["visibilityDistance"] == 1.5 and fake["c"].calls[0]["gridSize"] == 0.25
    for step in traj["plan"]["low_actions"]:
        r = sim.step(to_action(step["api_action"]))
        assert r.action_success, (step, r.error_message)
    assert sim.goal_status().success
    look = [c for c in fake["c"].calls if c["action"] == "TeleportFull"][1:]
    assert look and all("horizon" in c for c in look)  # LookUp/LookDown as ALFRED: TeleportFull +-15
    sim.close()
    assert fake["c"].stopped


def test_thor_adapter_refuses_procedural_and_reports_missing_ai2thor():
    sim = ThorSimulator(controller_factory=FakeController)
    with pytest.raises(InvalidReset):
        sim.reset(options=ResetRequest(procedural=ProceduralSpec(kind="n_objects", floor_plan="FloorPlan1")))
    try:
        import ai2thor  # noqa: F401
    except ImportError:
        with pytest.raises(Unavailable):
            default_controller(300, 300)


def test_thor_adapter_tracks_alfred_heat_state():
    sim = ThorSimulator(controller_factory=FakeController)
    traj = next(t for t in load_split("valid_seen").values() if t["task_type"] == "pick_heat_then_place_in_recep")
    sim.reset(options=ResetRequest(traj_data=traj, render=False))
    for step in traj["plan"]["low_actions"]:
        sim.step(to_action(step["api_action"]))
    assert sim.heated and sim.goal_status().success
    assert sim.step(Action(action="Stop")).terminated
