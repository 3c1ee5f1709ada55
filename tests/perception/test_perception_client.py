"""The typed client against the real app (ASGI transport): models back, errors as their classes."""

import uuid

import httpx
import pytest
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.synthetic import Box, frame_payload
from robogpt_shared import geometry as g
from robogpt_shared.clients.perception import PerceptionClient
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    FrameRequest,
    FrameShapeMismatch,
    UnknownEpisode,
)

TABLE = Box(3, "DiningTable", (-1.0, 0.0, 1.4), (0.0, 0.7, 2.2))


@pytest.fixture
async def client(redis_url):
    app = create_app(PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:"))
    async with app.router.lifespan_context(app):
        c = PerceptionClient("http://perception", transport=httpx.ASGITransport(app=app))
        yield c
        await c.aclose()


async def test_client_round_trip_and_errors(client):
    created = await client.create_map("ep", CreateMapRequest(targets=["Apple"]))
    assert created.created and "Apple" in created.channels
    frame = FrameRequest.model_validate(frame_payload(g.Pose(x=0, z=0, horizon=30), [TABLE], 0))
    response = await client.post_frame("ep", frame)
    assert response.version == 1 and "DiningTable" in response.confirmed
    state = await client.get_map("ep")
    assert state.frames == 1 and state.objects[0].object_type == "DiningTable"
    assert (await client.map_png("ep")).startswith(b"\x89PNG")
    bad = frame.model_copy(update={"width": 200})
    with pytest.raises(FrameShapeMismatch):
        await client.post_frame("ep", bad)
    assert (await client.delete_map("ep")).deleted
    with pytest.raises(UnknownEpisode):
        await client.get_map("ep")
    with pytest.raises(UnknownEpisode):
        await client.map_png("ep")


def test_frame_request_from_a_simulator_observation():
    from robogpt_shared.clients.perception import frame_request, object_type_of
    from robogpt_shared.contracts.simulator import Frames, Observation

    assert object_type_of("Apple|+01.00|+00.90|-00.50") == "Apple"
    assert object_type_of("Apple|+01.00|+00.90|-00.50|AppleSliced_3") == "AppleSliced"
    payload = frame_payload(g.Pose(x=1.0, z=2.0, rotation=90), [TABLE], 7)
    frames = Frames(width=300, height=300, rgb=payload["rgb"], depth=payload["depth"],
                    segmentation=payload["segmentation"], instance_ids={"3": "DiningTable|-00.50|+00.00|+01.80"})
    obs = Observation(episode_id="e", step=7, pose=g.Pose(x=1.0, z=2.0, rotation=90), held_object=None,
                      visible_objects=[], frames=frames)
    req = frame_request(obs)
    assert req.step == 7 and req.pose.rotation == 90
    assert [(i.id, i.object_type) for i in req.instances] == [(3, "DiningTable")]
    with pytest.raises(ValueError):
        frame_request(obs.model_copy(update={"frames": None}))
