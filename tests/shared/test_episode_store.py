"""The episode store against a real Redis: atomic updates, steps, TTL, paging, schema checks."""

from __future__ import annotations

import asyncio
import uuid

import pytest
import redis.asyncio as aioredis

from robogpt_shared.contracts.episode import EpisodeState, EpisodeStatus, StepRecord
from robogpt_shared.store import EpisodeConflict, EpisodeNotFound, EpisodeStore, StoreSchemaMismatch


@pytest.fixture
async def store(redis_url):
    s = EpisodeStore(aioredis.Redis.from_url(redis_url), prefix=f"t{uuid.uuid4().hex[:8]}", ttl_s=60)
    yield s
    await s.aclose()


def new_state(**kw) -> EpisodeState:
    kw.setdefault("task", {"kind": "alfred", "trajectory": "valid_seen/x/y"})
    return EpisodeState(episode_id=kw.pop("episode_id", uuid.uuid4().hex), instruction="put a mug in the sink", **kw)


async def test_create_get_and_duplicate(store):
    s = await store.create(new_state(episode_id="e1"))
    got = await store.get("e1")
    assert got == s and got.schema_version == 1 and got.status is EpisodeStatus.QUEUED
    with pytest.raises(EpisodeConflict):
        await store.create(new_state(episode_id="e1"))
    with pytest.raises(EpisodeNotFound):
        await store.get("nope")


async def test_concurrent_writers_lose_no_update(store, redis_url):
    await store.create(new_state(episode_id="c"))
    other = EpisodeStore(aioredis.Redis.from_url(redis_url), prefix=store.prefix)

    def bump(state: EpisodeState) -> EpisodeState:
        state.steps_taken += 1
        return state

    def fail(state: EpisodeState) -> EpisodeState:
        state.failed_actions += 1
        return state

    # two writers (two connections), 40 read-modify-write updates each, interleaved
    await asyncio.gather(*[store.update("c", bump) for _ in range(40)], *[other.update("c", fail) for _ in range(40)])
    final = await store.get("c")
    assert (final.steps_taken, final.failed_actions, final.revision) == (40, 40, 80)
    await other.aclose()


async def test_a_change_that_breaks_the_contract_writes_nothing(store):
    await store.create(new_state(episode_id="b"))

    def bad(state: EpisodeState) -> EpisodeState:
        state.steps_taken = -5  # violates ge=0 (assignment is not validated, the store checks)
        return state

    with pytest.raises(Exception):
        await store.update("b", bad)
    assert (await store.get("b")).revision == 0


async def test_steps_ttl_and_paging(store):
    states = [await store.create(new_state()) for _ in range(5)]
    eid = states[0].episode_id
    for i in range(3):
        await store.append_step(eid, StepRecord(index=i, action="MoveAhead", success=i != 1))
    recs = await store.steps(eid)
    assert [r.index for r in recs] == [0, 1, 2] and [r.success for r in recs] == [True, False, True]
    assert 0 < await store.redis.ttl(store._key(eid)) <= 60
    assert 0 < await store.redis.ttl(store._steps_key(eid)) <= 60
    with pytest.raises(EpisodeNotFound):
        await store.append_step("missing", StepRecord(index=0, action="Stop", success=True))

    page1 = await store.list(limit=3)
    page2 = await store.list(before=page1[-1].created_at, limit=3)
    ids = [s.episode_id for s in page1 + page2]
    assert sorted(ids) == sorted(s.episode_id for s in states) and len(set(ids)) == 5
    assert await store.delete(eid) and not await store.delete(eid)
    assert eid not in [s.episode_id for s in await store.list(limit=10)]


async def test_foreign_schema_is_reported_not_misread(store):
    await store.redis.set(store._key("old"), b'{"schema_version": 0, "episode_id": "old"}')
    with pytest.raises(StoreSchemaMismatch):
        await store.get("old")
