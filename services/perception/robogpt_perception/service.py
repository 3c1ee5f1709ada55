"""The perception service: frames into an episode's global semantic map, and the map back out.

No FastAPI here. The map state lives in Redis (`RedisMapStore`); a frame is decoded and run
through the backend once, then applied to the latest stored map under an optimistic
check-and-set, re-applied to a fresh read if another replica wrote first.
"""

from __future__ import annotations

import asyncio
import base64
import random
import re
import time
import weakref
import zlib

import numpy as np
from prometheus_client import CollectorRegistry, Counter, Histogram
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameRequest,
    FrameResponse,
    InvalidEpisodeId,
    MapConflict,
    MapExists,
    MapObject,
    MapResponse,
    ObservedObject,
    PoseOffMap,
    UnknownEpisode,
)

from robogpt_perception.backends import PERCEPTION_BACKENDS, PerceptionBackend
from robogpt_perception.channels import canonical_or_raise, choose_channels, scene_types
from robogpt_perception.frames import Frame, decode_frame
from robogpt_perception.render import render_png
from robogpt_perception.semantic_map import N_BASE, FrameUpdate, MapParams, Observation, SemanticMap
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.store import MapMeta, MapRecord, RedisMapStore, TypeStats

EPISODE_ID = re.compile(r"^[A-Za-z0-9_.:-]{1,128}$")


def check_episode_id(episode_id: str) -> str:
    if not EPISODE_ID.match(episode_id):
        raise InvalidEpisodeId("episode ids are 1-128 characters of A-Z a-z 0-9 _ . : -",
                               detail={"episode_id": episode_id[:200]})
    return episode_id


class PerceptionMetrics:
    """Prometheus collectors of the frame path (registered in the app's registry by main.py)."""

    def __init__(self, registry: CollectorRegistry) -> None:
        self.perceive = Histogram("perception_backend_seconds", "backend time per frame", registry=registry,
                                  buckets=(0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.15, 0.25, 0.5, 1))
        self.update = Histogram("perception_map_update_seconds", "map update time per frame", registry=registry,
                                buckets=(0.002, 0.005, 0.01, 0.015, 0.02, 0.03, 0.05, 0.1, 0.25))
        self.conflicts = Counter("perception_map_conflicts_total", "lost check-and-set races", registry=registry)


class PerceptionService:
    def __init__(self, settings: PerceptionSettings, store: RedisMapStore, backend: PerceptionBackend,
                 metrics: PerceptionMetrics | None = None) -> None:
        self.settings = settings
        self.store = store
        self.backend = backend
        self.metrics = metrics or PerceptionMetrics(CollectorRegistry())
        # frames of one episode are applied one at a time within a replica; across replicas the
        # Redis check-and-set decides, and the loser re-applies its frame to the winner's map
        self._locks: weakref.WeakValueDictionary[str, asyncio.Lock] = weakref.WeakValueDictionary()

    def _params(self, meta: MapMeta) -> MapParams:
        s = self.settings
        return MapParams(
            resolution=meta.resolution, size=meta.size, max_depth=s.max_depth,
            obstacle_min_height=s.obstacle_min_height, obstacle_max_height=s.obstacle_max_height,
            refresh_radius_cells=s.refresh_radius_cells, refresh_min_visible=s.refresh_min_visible,
        )

    @staticmethod
    def _info(meta: MapMeta) -> dict:
        return {
            "episode_id": meta.episode_id, "version": meta.version, "channels": meta.channels,
            "resolution": meta.resolution, "size": meta.size, "origin": meta.origin,
            "confirm_pixels": meta.confirm_pixels, "frames": meta.frames, "backend": meta.backend,
        }

    async def _load(self, episode_id: str) -> MapRecord:
        record = await self.store.load(check_episode_id(episode_id))
        if record is None:
            raise UnknownEpisode(f"no map for episode {episode_id!r}", detail={"episode_id": episode_id})
        return record

    def backends(self) -> BackendListResponse:
        """Every registered backend, installed here or not, and the one this service runs."""
        return BackendListResponse(backends=PERCEPTION_BACKENDS.status(), active=self.settings.backend)

    # --- create / delete -----------------------------------------------------------------------
    async def create_map(self, episode_id: str, req: CreateMapRequest) -> CreateMapResponse:
        check_episode_id(episode_id)
        targets = sorted({canonical_or_raise(t) for t in req.targets})
        candidates = sorted({canonical_or_raise(t) for t in req.candidates})
        scene_types(req.scene)  # validates the floor plan
        meta = MapMeta(
            episode_id=episode_id, version=0,
            channels=choose_channels(targets, candidates, req.scene),
            resolution=self.settings.resolution, size=self.settings.map_size, origin=req.origin,
            confirm_pixels=req.confirm_pixels or self.settings.confirm_pixels,
            targets=targets, candidates=candidates, scene=req.scene, backend=self.backend.name,
        )
        grid = np.zeros((len(meta.channels), meta.size, meta.size), dtype=bool)
        record = MapRecord(meta=meta, grid=grid)
        if await self.store.save(record, expected_version=None):
            return CreateMapResponse(**self._info(record.meta), created=True)
        existing = await self._load(episode_id)
        same = {k: getattr(existing.meta, k) for k in ("channels", "confirm_pixels", "targets", "candidates", "scene")}
        if same != {k: getattr(meta, k) for k in same} or (req.origin is not None and req.origin != existing.meta.origin):
            raise MapExists(f"episode {episode_id!r} already has a map with another configuration",
                            detail={"existing": self._info(existing.meta)})
        return CreateMapResponse(**self._info(existing.meta), created=False)

    async def delete_map(self, episode_id: str) -> DeleteMapResponse:
        if not await self.store.delete(check_episode_id(episode_id)):
            raise UnknownEpisode(f"no map for episode {episode_id!r}", detail={"episode_id": episode_id})
        return DeleteMapResponse(episode_id=episode_id, deleted=True)

    # --- frames ---------------------------------------------------------------------------------
    async def process_frame(self, episode_id: str, req: FrameRequest) -> FrameResponse:
        check_episode_id(episode_id)
        frame = decode_frame(req)
        t = time.perf_counter()
        observation = await asyncio.to_thread(self.backend.perceive, frame)
        self.metrics.perceive.observe(time.perf_counter() - t)
        lock = self._locks.setdefault(episode_id, asyncio.Lock())
        async with lock:
            for attempt in range(self.settings.cas_retries):
                record = await self._load(episode_id)
                expected = record.meta.version
                update = await asyncio.to_thread(self._apply, record, frame, observation)
                if await self.store.save(record, expected_version=expected):
                    return self._frame_response(record.meta, frame, update)
                self.metrics.conflicts.inc()
                await asyncio.sleep(random.uniform(0, 0.005 * 2**min(attempt, 6)))
        raise MapConflict(f"map of episode {episode_id!r} kept changing; frame not applied",
                          detail={"retries": self.settings.cas_retries})

    def _apply(self, record: MapRecord, frame: Frame, obs: Observation) -> FrameUpdate:
        meta = record.meta
        origin = meta.origin if meta.origin is not None else (frame.pose.x, frame.pose.z)
        smap = SemanticMap(meta.channels, self._params(meta), origin, record.grid)
        if smap.cell_of(frame.pose.x, frame.pose.z) is None:
            half = meta.size * meta.resolution / 2
            raise PoseOffMap(
                f"pose ({frame.pose.x}, {frame.pose.z}) is off the map "
                f"(x in {origin[0] - half:.2f}..{origin[0] + half:.2f}, z in {origin[1] - half:.2f}..{origin[1] + half:.2f})",
                detail={"pose": [frame.pose.x, frame.pose.z], "origin": list(origin), "half_extent_m": half},
            )
        t = time.perf_counter()
        update = smap.integrate(obs, frame.pose)
        self.metrics.update.observe(time.perf_counter() - t)
        types = dict(meta.types)
        for typ, pixels in update.type_pixels.items():
            old = types.get(typ)
            types[typ] = TypeStats(
                max_pixels=max(pixels, old.max_pixels if old else 0),
                frames=(old.frames if old else 0) + 1, last_step=frame.step,
            )
        for typ in update.cleared:  # the map no longer holds it anywhere: it leaves the inventory
            if typ not in update.type_pixels and not smap.channel(typ).any():
                types.pop(typ, None)
        record.meta = meta.model_copy(update={
            "origin": origin, "frames": meta.frames + 1, "step": frame.step, "agent": frame.pose,
            "path": [*meta.path, (frame.pose.x, frame.pose.z)], "types": types,
        })
        return update

    def _frame_response(self, meta: MapMeta, frame: Frame, update: FrameUpdate) -> FrameResponse:
        objects = [
            ObservedObject(object_type=i.object_type, object_id=i.object_id, pixels=i.pixels,
                           centroid=i.centroid, cell=i.cell, mapped=i.mapped)
            for i in update.instances
        ]
        return FrameResponse(
            episode_id=meta.episode_id, step=frame.step, version=meta.version,
            inventory=meta.inventory(), confirmed=meta.confirmed(), objects=objects, cleared=update.cleared,
        )

    # --- reading the map ------------------------------------------------------------------------
    def _smap(self, record: MapRecord) -> SemanticMap:
        meta = record.meta
        return SemanticMap(meta.channels, self._params(meta), meta.origin or (0.0, 0.0), record.grid)

    async def get_map(self, episode_id: str) -> MapResponse:
        record = await self._load(episode_id)
        meta, smap = record.meta, self._smap(record)
        confirmed = set(meta.confirmed())
        objects = [
            MapObject(object_type=name, cells=cells, centroid=centroid, cell=cell, confirmed=name in confirmed)
            for name in meta.channels[N_BASE:]
            for cells, centroid, cell in smap.blobs(name)
        ]
        grid = base64.b64encode(zlib.compress(np.packbits(record.grid).tobytes(), 6)).decode("ascii")
        return MapResponse(
            **self._info(meta), step=meta.step, agent=meta.agent, path=meta.path,
            inventory=meta.inventory(), confirmed=meta.confirmed(), objects=objects, grid=grid,
        )

    async def map_png(self, episode_id: str) -> bytes:
        record = await self._load(episode_id)
        return await asyncio.to_thread(render_png, self._smap(record), record.meta.agent, record.meta.path)
