"""The episodes API's logic: create (idempotently) and enqueue, read, page, cancel."""

from __future__ import annotations

import asyncio
import hashlib
import uuid
from collections.abc import Awaitable, Callable, Collection
from datetime import datetime
from pathlib import Path

import redis.asyncio as aioredis

from robogpt_shared.contracts.episode import REFERENCE_PLANNER, EpisodeState, EpisodeStatus
from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeRequest,
    EpisodeFinished,
    EpisodeListResponse,
    EpisodeResponse,
    EpisodeSummary,
    IdempotencyKeyReused,
    PerceptionBackendUnavailable,
    UnknownPlannerBackend,
)
from robogpt_shared.store import EpisodeNotFound, EpisodeStore
from robogpt_orchestrator.events import follow, publish
from robogpt_orchestrator.queue import queue_key
from robogpt_orchestrator.tasks import resolve_task


def check_perception(wanted: str, served: str | None) -> None:
    """PerceptionBackendUnavailable unless the perception service serves `wanted` (None: it cannot say)."""
    if served is not None and wanted != served:
        raise PerceptionBackendUnavailable(
            f"the perception service serves {served!r}, not {wanted!r}",
            detail={"wanted": wanted, "served": served, "hint": "start perception with PERCEPTION_BACKEND="
                    f"{wanted}, or ask for {served!r}"})


def episode_response(state: EpisodeState) -> EpisodeResponse:
    current = state.plan[state.step_index] if state.step_index < len(state.plan) else None
    return EpisodeResponse(
        **state.model_dump(include=set(EpisodeResponse.model_fields) - {"current_subgoal"}),
        current_subgoal=current,
    )


class EpisodeService:
    """`data_dirs`: where task files may be; `planner_backends`: the planner backends registered now;
    `perception_backend`: the backend the perception service serves. Either is None when its service
    cannot say: the episode is then taken, and a wrong name fails in the worker."""

    def __init__(self, store: EpisodeStore, redis: aioredis.Redis, *, idempotency_ttl_s: int,
                 data_dirs: list[Path] | None = None,
                 planner_backends: Callable[[], Awaitable[Collection[str] | None]] | None = None,
                 perception_backend: Callable[[], Awaitable[str | None]] | None = None) -> None:
        self.store = store
        self.redis = redis
        self.idempotency_ttl_s = idempotency_ttl_s
        self.data_dirs = list(data_dirs or [])
        self.planner_backends = planner_backends
        self.perception_backend = perception_backend

    async def admit(self, request: CreateEpisodeRequest) -> None:
        """Refuses at the door (422) what a worker could not run: a task file outside the data folders,
        missing or not a trajectory, an unknown trajectory, an invalid procedural spec, an unknown
        planner backend, a perception backend the perception service does not serve."""
        await asyncio.to_thread(resolve_task, request.task, self.data_dirs, request.options)
        backend = request.options.planner_backend
        if backend != REFERENCE_PLANNER and self.planner_backends is not None:
            known = await self.planner_backends()
            if known is not None and backend not in known:
                raise UnknownPlannerBackend(f"no planner backend {backend!r}",
                                            detail={"known": sorted({*known, REFERENCE_PLANNER})})
        if self.perception_backend is not None:
            check_perception(request.options.perception_backend, await self.perception_backend())

    def _idem_key(self, key: str) -> str:
        return f"{self.store.prefix}:idem:{hashlib.sha256(key.encode()).hexdigest()}"

    async def create(self, request: CreateEpisodeRequest, idempotency_key: str | None) -> tuple[EpisodeState, bool]:
        """Check, store and enqueue a new episode; with a key seen before, the episode made then."""
        await self.admit(request)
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
            task=request.task,
            options=request.options,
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
        await publish(self.redis, self.store.prefix, episode_id, "status", {"status": "cancelled"},
                      ttl_s=self.store.ttl_s)
        return episode_response(state)

    def events(self, episode_id: str, *, after: str = "0-0", block_ms: int = 1000):
        return follow(self.redis, self.store.prefix, episode_id, after=after, block_ms=block_ms)
