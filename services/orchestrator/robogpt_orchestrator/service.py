"""The episodes API's logic: create (idempotently) and enqueue, read, page, cancel."""

from __future__ import annotations

import hashlib
import uuid
from datetime import datetime

import redis.asyncio as aioredis

from robogpt_shared.contracts.episode import EpisodeState, EpisodeStatus
from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeRequest,
    EpisodeFinished,
    EpisodeListResponse,
    EpisodeResponse,
    EpisodeSummary,
    IdempotencyKeyReused,
)
from robogpt_shared.store import EpisodeNotFound, EpisodeStore
from robogpt_orchestrator.events import follow, publish
from robogpt_orchestrator.queue import queue_key


def episode_response(state: EpisodeState) -> EpisodeResponse:
    current = state.plan[state.step_index] if state.step_index < len(state.plan) else None
    return EpisodeResponse(
        **state.model_dump(include=set(EpisodeResponse.model_fields) - {"current_subgoal"}),
        current_subgoal=current,
    )


class EpisodeService:
    def __init__(self, store: EpisodeStore, redis: aioredis.Redis, *, idempotency_ttl_s: int) -> None:
        self.store = store
        self.redis = redis
        self.idempotency_ttl_s = idempotency_ttl_s

    def _idem_key(self, key: str) -> str:
        return f"{self.store.prefix}:idem:{hashlib.sha256(key.encode()).hexdigest()}"

    async def create(self, request: CreateEpisodeRequest, idempotency_key: str | None) -> tuple[EpisodeState, bool]:
        """Store and enqueue a new episode; with a key seen before, the episode made then."""
        episode_id = uuid.uuid4().hex
        fingerprint = hashlib.sha256(request.model_dump_json().encode()).hexdigest()
        if idempotency_key is not None:
            slot = self._idem_key(idempotency_key)
            claimed = await self.redis.set(slot, f"{episode_id}:{fingerprint}", nx=True, ex=self.idempotency_ttl_s)
            if not claimed:
                raw = (await self.redis.get(slot) or b":").decode()
                existing_id, _, existing_fp = raw.partition(":")
                if existing_fp != fingerprint:
                    raise IdempotencyKeyReused("this Idempotency-Key was used with a different request")
                try:
                    return await self.store.get(existing_id), False
                except EpisodeNotFound:
                    episode_id = existing_id  # the first request died between claim and create
        state = EpisodeState(
            episode_id=episode_id,
            instruction=request.instruction,
            step_instructions=list(request.step_instructions or []),
            task=request.task.model_dump(mode="json"),
            options=request.options.model_dump(mode="json"),
        )
        await self.store.create(state)
        await self.redis.xadd(queue_key(self.store.prefix), {"episode_id": episode_id})
        return state, True

    async def get(self, episode_id: str) -> EpisodeResponse:
        return episode_response(await self.store.get(episode_id))

    async def list(self, before: datetime | None, limit: int) -> EpisodeListResponse:
        states = await self.store.list(before=before, limit=limit)
        summaries = [
            EpisodeSummary(**s.model_dump(include=set(EpisodeSummary.model_fields))) for s in states
        ]
        next_before = states[-1].created_at if len(states) == limit else None
        return EpisodeListResponse(episodes=summaries, next_before=next_before)

    async def cancel(self, episode_id: str) -> EpisodeResponse:
        def mark(state: EpisodeState) -> EpisodeState:
            if state.status.finished:
                raise EpisodeFinished(f"episode {episode_id} already {state.status.value}")
            state.status = EpisodeStatus.CANCELLED
            return state

        state = await self.store.update(episode_id, mark)
        await publish(self.redis, self.store.prefix, episode_id, "status", {"status": "cancelled"})
        return episode_response(state)

    def events(self, episode_id: str, *, after: str = "0-0", block_ms: int = 1000):
        return follow(self.redis, self.store.prefix, episode_id, after=after, block_ms=block_ms)
