"""The HTTP service (TestClient(create_app)), the typed client over it, and the in-process client."""

import json

import httpx
import pytest
from fastapi.testclient import TestClient
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.contracts.simulator import (
    Action,
    CorruptTrajectory,
    EpisodeNotFound,
    InvalidAction,
    ResetRequest,
    UnknownObject,
    UnknownTrajectory,
)
from robogpt_simulator.inprocess import InProcessSimulatorClient
from robogpt_simulator.main import build_service, create_app
from robogpt_simulator.settings import SimulatorSettings

from tests.simulator.conftest import make_traj

TRAJ = "valid_seen/pick_two_obj_and_place-KeyChain-None-Sofa-202/trial_T20190908_102840_789300"


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(SimulatorSettings())) as c:
        yield c


def _reset(client, **body):
    r = client.post("/episodes", json={"render": False, **body})
    assert r.status_code == 201, r.text
    return r.json()


def test_reset_from_shipped_trajectory_and_step(client):
    ep = _reset(client, trajectory_id=TRAJ)
    assert ep["scene"] == "FloorPlan202" and ep["goal"]["task_type"] == "pick_two_obj_and_place"
    assert ep["expert_path_length"] > 10 and ep["observation"]["pose"]["rotation"] == 270
    r = client.post(f"/episodes/{ep['episode_id']}/step", json={"action": {"action": "LookDown"}})
    assert r.status_code == 200 and r.json()["action_success"] and r.json()["observation"]["pose"]["horizon"] == 45
    goal = client.get(f"/episodes/{ep['episode_id']}/goal").json()
    assert goal["status"]["total_conditions"] == 2 and goal["steps"] == 1
    state = client.get(f"/episodes/{ep['episode_id']}/state").json()
    assert state["steps"] == 1 and any(o["object_type"] == "KeyChain" for o in state["objects"])


def test_reset_from_uploaded_traj_data(client):
    ep = _reset(client, traj_data=make_traj(poses=[("Apple", (-2.10, 0.90, 1.09))]))
    assert ep["scene"] == "FloorPlan1" and ep["goal_text"] == "test task"


@pytest.mark.parametrize("body, status, code", [
    ({"trajectory_id": "valid_seen/nope/trial"}, 404, "unknown_trajectory"),
    ({"traj_data": {"task_type": "pick_and_place_simple"}}, 422, "corrupt_trajectory"),
    ({"traj_data": make_traj(floor_plan="FloorPlan999")}, 404, "unknown_scene"),
    ({"traj_data": make_traj(task_type="juggle")}, 422, "corrupt_trajectory"),
    ({}, 422, "invalid_reset"),
    ({"trajectory_id": TRAJ, "traj_data": make_traj()}, 422, "invalid_reset"),
    ({"trajectory_id": TRAJ, "bogus": 1}, 422, "invalid_input"),
])
def test_bad_resets_are_4xx_with_a_code(client, body, status, code):
    r = client.post("/episodes", json=body)
    assert r.status_code == status and r.json()["error"]["code"] == code, r.text


def test_corrupt_json_upload(client):
    r = client.post("/episodes", content=b'{"traj_data": {"scene": ', headers={"content-type": "application/json"})
    assert r.status_code == 400 and r.json()["error"]["code"] == "malformed_json"


def test_bad_steps_are_4xx_and_leave_state_intact(client):
    ep = _reset(client, traj_data=make_traj(poses=[("Apple", (-2.10, 0.90, 1.09))]))
    url = f"/episodes/{ep['episode_id']}"
    before = client.get(f"{url}/state").json()
    for action, status, code in [
        ({"action": "Teleport"}, 422, "invalid_action"),
        ({"action": "PickupObject"}, 422, "invalid_action"),
        ({"action": "PickupObject", "object_id": "Apple|+09.00|+09.00|+09.00"}, 404, "unknown_object"),
        ({"action": "PickupObject", "mask": "not-base64!"}, 422, "invalid_mask"),
        ({"action": "MoveAhead", "extra": 1}, 422, "invalid_input"),
    ]:
        r = client.post(f"{url}/step", json={"action": action})
        assert r.status_code == status and r.json()["error"]["code"] == code, (action, r.text)
    assert client.get(f"{url}/state").json() == before
    assert client.post("/episodes/nope/step", json={"action": {"action": "MoveAhead"}}).json()["error"]["code"] == "episode_not_found"


def test_oversized_mask_is_rejected(client):
    import numpy as np
    from robogpt_shared.geometry import encode_segmentation

    ep = _reset(client, traj_data=make_traj())
    big = encode_segmentation(np.ones((400, 400), dtype=np.uint16))
    r = client.post(f"/episodes/{ep['episode_id']}/step", json={"action": {"action": "PickupObject", "mask": big}})
    assert r.status_code == 413 and r.json()["error"]["code"] == "mask_too_large"


def test_a_live_episode_is_never_evicted_and_a_dead_ones_lease_runs_out(monkeypatch):
    import robogpt_simulator.main as sim_main

    now = [1000.0]
    settings = SimulatorSettings(max_episodes=4, lease_s=60)
    service = build_service(settings)
    service._clock = lambda: now[0]
    monkeypatch.setattr(sim_main, "build_service", lambda _: service)
    with TestClient(create_app(settings)) as client:
        ids = [_reset(client, traj_data=make_traj())["episode_id"] for _ in range(4)]
        for _ in range(3):  # a flood from outside: refused, nobody's episode dropped
            r = client.post("/episodes", json={"render": False, "traj_data": make_traj()})
            assert (r.status_code, r.json()["error"]["code"]) == (503, "at_capacity")
            assert int(r.headers["Retry-After"]) == 60
        now[0] += 59
        for eid in ids[1:]:  # three workers step theirs, renewing their leases; the first is silent
            assert client.get(f"/episodes/{eid}/state").status_code == 200
        assert int(client.post("/episodes", json={"render": False, "traj_data": make_traj()})
                   .headers["Retry-After"]) == 1
        now[0] += 2  # the silent one's lease ran out: its slot is free, the others live on
        fresh = _reset(client, traj_data=make_traj())["episode_id"]
        assert client.get(f"/episodes/{ids[0]}/state").status_code == 404
        for eid in [*ids[1:], fresh]:
            assert client.get(f"/episodes/{eid}/state").status_code == 200
        assert service.live == 4
        assert client.delete(f"/episodes/{fresh}").status_code == 204
        assert client.delete(f"/episodes/{fresh}").status_code == 404
        assert service.live == 3


def test_trajectory_listing(client):
    r = client.get("/trajectories/valid_seen")
    assert r.status_code == 200 and len(r.json()["ids"]) == 251 and TRAJ in r.json()["ids"]
    assert client.get("/trajectories/test_unseen").json()["error"]["code"] == "unknown_trajectory"


async def test_typed_client_maps_errors_back():
    app = create_app(SimulatorSettings())
    transport = httpx.ASGITransport(app=app)
    async with SimulatorClient("http://sim", transport=transport) as sim:
        ep = await sim.reset(ResetRequest(trajectory_id=TRAJ, render=False))
        r = await sim.step(ep.episode_id, Action(action="RotateLeft"))
        assert r.action_success and r.observation.pose.rotation == 180
        with pytest.raises(InvalidAction):
            await sim.step(ep.episode_id, Action(action="Jump"))
        with pytest.raises(UnknownObject):
            await sim.step(ep.episode_id, Action(action="OpenObject", object_id="Fridge|+00.00|+00.00|+00.00"))
        with pytest.raises(UnknownTrajectory):
            await sim.reset(ResetRequest(trajectory_id="valid_seen/x/y"))
        with pytest.raises(CorruptTrajectory):
            await sim.reset(ResetRequest(traj_data={"scene": {}}))
        with pytest.raises(EpisodeNotFound):
            await sim.state("missing")
        assert (await sim.goal(ep.episode_id)).steps == 1


async def test_in_process_client_has_the_same_interface_and_results():
    inproc = InProcessSimulatorClient(build_service(SimulatorSettings()))
    app = create_app(SimulatorSettings())
    async with SimulatorClient("http://sim", transport=httpx.ASGITransport(app=app)) as http:
        results = []
        for sim in (inproc, http):
            ep = await sim.reset(ResetRequest(trajectory_id=TRAJ, render=False, seed=3))
            steps = [await sim.step(ep.episode_id, Action(action=a)) for a in ("LookDown", "RotateLeft", "MoveAhead")]
            results.append([(s.action_success, s.observation.pose, len(s.observation.visible_objects)) for s in steps])
            with pytest.raises(InvalidAction):
                await sim.step(ep.episode_id, Action(action="PutObject"))
        assert results[0] == results[1]
    assert set(dir(SimulatorClient)) >= {m for m in dir(InProcessSimulatorClient) if not m.startswith("_")}
    _ = json
