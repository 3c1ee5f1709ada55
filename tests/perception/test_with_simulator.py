"""End to end with the built-in simulator (in process): its rendered frames, through
`frame_request`, map what it reports as visible."""

import uuid

import pytest

pytest.importorskip("robogpt_simulator", reason="needs the built-in simulator package")

from robogpt_perception.backends import build_backend
from robogpt_perception.service import PerceptionService
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.store import RedisMapStore
from robogpt_shared.clients.perception import frame_request
from robogpt_shared.contracts.perception import CreateMapRequest
from robogpt_shared.contracts.simulator import Action, ResetRequest
from robogpt_shared.alfred import load_split
from robogpt_simulator.inprocess import InProcessSimulatorClient


async def test_simulator_frames_map_the_objects_it_reports_visible(redis_url):
    from redis.asyncio import Redis

    settings = PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:", confirm_pixels=1)
    redis = Redis.from_url(redis_url)
    service = PerceptionService(settings, RedisMapStore(redis, prefix=settings.key_prefix, ttl_s=60),
                                build_backend("gt"))
    sim = InProcessSimulatorClient()
    try:
        trajectory = min(load_split("valid_seen"))
        reset = await sim.reset(ResetRequest(trajectory_id=trajectory))
        scene = reset.scene
        await service.create_map("sim", CreateMapRequest(scene=scene, targets=[reset.goal.object_type]))
        observations = [reset.observation]
        for _ in range(3):
            observations.append((await sim.step(reset.episode_id, Action(action="RotateRight"))).observation)
        seen, inventory = set(), set()
        for obs in observations:
            response = await service.process_frame("sim", frame_request(obs))
            seen |= {o.object_type for o in obs.visible_objects}
            inventory = set(response.inventory)
        assert seen and seen <= inventory | {"Floor"}
        state = await service.get_map("sim")
        assert state.frames == 4 and {o.object_type for o in state.objects}
    finally:
        await sim.aclose()
        await redis.aclose()
