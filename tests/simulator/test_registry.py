"""The simulator's backend registry, `GET /backends`, the reset's episode limits, and the port that
both the typed client and the in-process client implement."""

import copy

import httpx
import pytest
from fastapi.testclient import TestClient
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.simulator import Action, EpisodeOver, ResetRequest
from robogpt_shared.kit.errors import Unavailable
from robogpt_shared.kit.registry import Registry, UnknownBackendName
from robogpt_shared.ports import SimulatorPort
from robogpt_simulator import service as service_module
from robogpt_simulator.backends import registry
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.backends.limits import MAX_FAILURES, MAX_STEPS, EpisodeLimits
from robogpt_simulator.backends.thor import ThorSimulator
from robogpt_simulator.conformance import run_conformance
from robogpt_simulator.inprocess import InProcessSimulatorClient
from robogpt_simulator.main import build_service, create_app
from robogpt_simulator.settings import SimulatorSettings

TRAJ = "valid_seen/pick_two_obj_and_place-KeyChain-None-Sofa-202/trial_T20190908_102840_789300"


def test_the_registry_lists_both_backends_and_builds_the_builtin_one():
    assert registry.SIMULATORS.names() == ["builtin", "ai2thor"] == list(registry.BACKENDS)
    assert registry.SIMULATORS.entry("ai2thor").requires == ("ai2thor",)
    make = registry.simulator_factory(SimulatorSettings())
    sim = make("ep-1")
    assert isinstance(sim, BuiltinSimulator) and sim.episode_id == "ep-1"


def test_an_unknown_backend_is_a_value_error_at_startup():
    with pytest.raises(ValueError, match="unknown simulator backend 'nope'") as info:
        build_service(SimulatorSettings(backend="nope"))
    assert isinstance(info.value, UnknownBackendName)


def test_ai2thor_is_built_through_the_registry_where_it_is_installed():
    settings = SimulatorSettings(backend="ai2thor")
    entry = registry.SIMULATORS.entry("ai2thor")
    if entry.missing():  # the service starts; every reset is a 503 that says why
        with pytest.raises(Unavailable, match="not installed: ai2thor"):
            registry.simulator_factory(settings)("ep-1")
    here = Registry("simulator")  # the same entry, its requirement met (the adapter imports without ai2thor)
    here.register("ai2thor", entry.target)
    sim = registry.simulator_factory(settings, here)("ep-2")
    assert isinstance(sim, ThorSimulator) and sim.episode_id == "ep-2"


def test_get_backends_lists_each_backend_and_the_active_one():
    with TestClient(create_app(SimulatorSettings())) as client:
        r = client.get("/backends")
    assert r.status_code == 200, r.text
    body = BackendListResponse.model_validate(r.json())
    assert body.active == "builtin"
    by_name = {b.name: b for b in body.backends}
    assert list(by_name) == ["builtin", "ai2thor"]
    assert by_name["builtin"].installed and by_name["builtin"].reason is None and by_name["builtin"].summary
    ai2thor = by_name["ai2thor"]
    assert ai2thor.installed == (not registry.SIMULATORS.entry("ai2thor").missing())
    if not ai2thor.installed:
        assert ai2thor.reason == "not installed: ai2thor"


def test_an_uninstalled_backend_is_listed_with_the_reason(monkeypatch):
    reg = copy.deepcopy(registry.SIMULATORS)
    reg.register("ghost", "no_such_module_xyz.sim:Ghost", requires=("no_such_module_xyz",), summary="not here")
    monkeypatch.setattr(service_module, "SIMULATORS", reg)
    with TestClient(create_app(SimulatorSettings())) as client:
        body = client.get("/backends").json()
    ghost = next(b for b in body["backends"] if b["name"] == "ghost")
    assert ghost == {"name": "ghost", "installed": False, "reason": "not installed: no_such_module_xyz",
                     "summary": "not here"}
    with pytest.raises(Unavailable, match="not installed: no_such_module_xyz"):
        registry.simulator_factory(SimulatorSettings(backend="ghost"), reg)("ep-1")


def test_episode_limits_default_to_alfreds_and_take_the_resets():
    assert (EpisodeLimits().max_steps, EpisodeLimits().max_failures) == (MAX_STEPS, MAX_FAILURES) == (1000, 10)
    request = ResetRequest(trajectory_id=TRAJ)
    assert (request.max_steps, request.max_failures) == (1000, 10)
    for bad in ({"max_steps": 0}, {"max_steps": 1001}, {"max_failures": 0}, {"max_failures": 11}):
        with pytest.raises(ValueError):
            ResetRequest(trajectory_id=TRAJ, **bad)
    sim = BuiltinSimulator(render=False)
    sim.reset(options=ResetRequest(trajectory_id=TRAJ, render=False, max_steps=3, max_failures=2))
    assert (sim.limits.max_steps, sim.limits.max_failures) == (3, 2)
    results = [sim.step(Action(action="RotateLeft")) for _ in range(3)]
    assert [r.truncated for r in results] == [False, False, True] and not results[-1].terminated
    with pytest.raises(EpisodeOver):
        sim.step(Action(action="RotateLeft"))
    sim.reset(options=ResetRequest(trajectory_id=TRAJ, render=False))  # a new episode, ALFRED's limits again
    assert (sim.limits.max_steps, sim.limits.max_failures, sim.steps) == (1000, 10, 0)


def test_the_thor_adapter_takes_the_resets_limits_too():
    from tests.simulator.fake_thor import FakeController

    sim = ThorSimulator(controller_factory=FakeController)
    sim.reset(options=ResetRequest(trajectory_id=TRAJ, render=False, max_steps=7, max_failures=4))
    assert (sim.limits.max_steps, sim.limits.max_failures) == (7, 4)


def test_conformance_catches_a_backend_that_ignores_the_resets_limits():
    class FixedLimits(BuiltinSimulator):
        def reset(self, seed=None, options=None):
            obs = super().reset(seed, options)
            self.limits = EpisodeLimits()  # ALFRED's, whatever the reset asked
            return obs

    failed = {c.name for c in run_conformance(FixedLimits, ResetRequest(trajectory_id=TRAJ, render=False)) if not c.ok}
    assert failed == {"truncation_at_reset_limits"}


async def test_the_in_process_and_the_typed_client_are_simulator_ports():
    inproc = InProcessSimulatorClient(build_service(SimulatorSettings()))
    assert isinstance(inproc, SimulatorPort)
    await inproc.warmup()
    assert await inproc.ready() is True
    assert (await inproc.backends()).active == "builtin"
    await inproc.aclose()
    app = create_app(SimulatorSettings())
    async with SimulatorClient("http://sim", transport=httpx.ASGITransport(app=app)) as http:
        assert isinstance(http, SimulatorPort)
        listed = await http.backends()
        assert listed == await inproc.backends()
        await http.warmup()
