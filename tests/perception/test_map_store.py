"""Map state in a real Redis: grid codec, check-and-set, TTL."""

import uuid

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from redis.asyncio import Redis
from robogpt_perception.store import MapMeta, MapRecord, RedisMapStore, decode_grid, encode_grid


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(1, 40), st.data())
def test_grid_codec_round_trips(channels, size, data):
    seed = data.draw(st.integers(0, 2**32 - 1))
    density = data.draw(st.sampled_from([0.0, 0.01, 0.5]))
    grid = np.random.default_rng(seed).random((channels, size, size)) < density
    grid[data.draw(st.integers(0, channels - 1))] = False  # an empty channel is skipped on the wire
    np.testing.assert_array_equal(decode_grid(encode_grid(grid), grid.shape), grid)


def meta(episode_id: str) -> MapMeta:
    return MapMeta(episode_id=episode_id, version=0, channels=["obstacle", "explored", "Fridge"], resolution=0.05,
                   size=32, origin=None, confirm_pixels=50, targets=[], candidates=[], scene=None, backend="gt")


@pytest.fixture
async def store(redis_url):
    redis = Redis.from_url(redis_url)
    yield RedisMapStore(redis, prefix=f"test:{uuid.uuid4().hex}:", ttl_s=60)
    await redis.aclose()


async def test_check_and_set_refuses_a_stale_version(store):
    grid = np.zeros((3, 32, 32), dtype=bool)
    record = MapRecord(meta("ep"), grid)
    assert await store.save(record, expected_version=None)
    assert not await store.save(MapRecord(meta("ep"), grid), expected_version=None)  # exists already
    first = await store.load("ep")
    second = await store.load("ep")
    first.grid[2, 3, 4] = True
    assert await store.save(first, expected_version=0)
    second.grid[0, 1, 1] = True
    assert not await store.save(second, expected_version=0)  # lost the race: nothing written
    stored = await store.load("ep")
    assert stored.meta.version == 1
    assert stored.grid[2, 3, 4] and not stored.grid[0, 1, 1]
    ttl = await store.redis.pttl(store.key("ep"))
    assert 0 < ttl <= 60_000
    assert await store.delete("ep") and not await store.delete("ep")
    assert await store.load("ep") is None
