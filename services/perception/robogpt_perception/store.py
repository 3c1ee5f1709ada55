"""Map state in Redis: one hash per episode, so any replica can serve any episode.

Key `<prefix><episode_id>` holds three fields: `version` (the optimistic-concurrency token, a
decimal integer), `meta` (`MapMeta.model_dump_json()`) and `grid` (zstd of: a little-endian uint16
count k, k uint16 channel indices, then `np.packbits` of those k non-empty channels; the others
are all zero). A write succeeds only if the stored version is still the one that was read (a Lua
check-and-set), so two replicas updating one episode never lose a frame: the loser re-reads and
re-applies. Every write refreshes the key's TTL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import zstandard
from pydantic import BaseModel, ConfigDict, Field
from redis.asyncio import Redis
from robogpt_shared.geometry import Pose

MAP_SCHEMA_VERSION = 1

_CAS = """
local current = redis.call('HGET', KEYS[1], 'version')
if (current or '') ~= ARGV[1] then return 0 end
redis.call('HSET', KEYS[1], 'version', ARGV[2], 'meta', ARGV[3], 'grid', ARGV[4])
redis.call('PEXPIRE', KEYS[1], ARGV[5])
return 1
"""


class TypeStats(BaseModel):
    model_config = ConfigDict(extra="forbid")

    max_pixels: int = Field(ge=0, description="most pixels of this type in one frame")
    frames: int = Field(ge=0)
    last_step: int = Field(ge=0)


class MapMeta(BaseModel):
    """Everything about an episode's map except the grid bits."""

    model_config = ConfigDict(extra="forbid")

    schema_version: int = MAP_SCHEMA_VERSION
    episode_id: str
    version: int = Field(ge=0)
    channels: list[str]
    resolution: float
    size: int
    origin: tuple[float, float] | None
    confirm_pixels: int
    targets: list[str]
    candidates: list[str]
    scene: str | None
    backend: str
    frames: int = 0
    step: int | None = None
    agent: Pose | None = None
    path: list[tuple[float, float]] = Field(default_factory=list)
    types: dict[str, TypeStats] = Field(default_factory=dict)

    def inventory(self) -> list[str]:
        return sorted(self.types)

    def confirmed(self) -> list[str]:
        return sorted(t for t, s in self.types.items() if s.max_pixels >= self.confirm_pixels)


@dataclass
class MapRecord:
    meta: MapMeta
    grid: np.ndarray  # bool (channels, size, size)


def encode_grid(grid: np.ndarray) -> bytes:
    used = np.nonzero(grid.reshape(grid.shape[0], -1).any(axis=1))[0].astype("<u2")
    header = np.concatenate([np.array([used.size], dtype="<u2"), used]).tobytes()
    return zstandard.ZstdCompressor(level=1).compress(header + np.packbits(grid[used]).tobytes())


def decode_grid(blob: bytes, shape: tuple[int, int, int]) -> np.ndarray:
    raw = zstandard.ZstdDecompressor().decompress(blob)
    k = int(np.frombuffer(raw, dtype="<u2", count=1)[0])
    used = np.frombuffer(raw, dtype="<u2", count=k, offset=2).astype(np.intp)
    grid = np.zeros(shape, dtype=bool)
    if k:
        cells = shape[1] * shape[2]
        bits = np.unpackbits(np.frombuffer(raw, dtype=np.uint8, offset=2 + 2 * k), count=k * cells)
        grid[used] = bits.view(bool).reshape(k, shape[1], shape[2])
    return grid


class RedisMapStore:
    def __init__(self, redis: Redis, *, prefix: str, ttl_s: int) -> None:
        self.redis = redis
        self.prefix = prefix
        self.ttl_ms = ttl_s * 1000
        self._cas = redis.register_script(_CAS)

    def key(self, episode_id: str) -> str:
        return f"{self.prefix}{episode_id}"

    async def ping(self) -> None:
        await self.redis.ping()

    async def load(self, episode_id: str) -> MapRecord | None:
        meta_raw, grid_raw = await self.redis.hmget(self.key(episode_id), ["meta", "grid"])
        if meta_raw is None or grid_raw is None:
            return None
        meta = MapMeta.model_validate_json(meta_raw)
        grid = decode_grid(grid_raw, (len(meta.channels), meta.size, meta.size))
        return MapRecord(meta=meta, grid=grid)

    async def save(self, record: MapRecord, *, expected_version: int | None) -> bool:
        """Write `record` as version expected + 1 (or 0 when creating); False if another write won."""
        new_version = 0 if expected_version is None else expected_version + 1
        meta = record.meta.model_copy(update={"version": new_version})
        expected = "" if expected_version is None else str(expected_version)
        ok = await self._cas(
            keys=[self.key(meta.episode_id)],
            args=[expected, str(new_version), meta.model_dump_json(), encode_grid(record.grid), self.ttl_ms],
        )
        if ok:
            record.meta = meta
        return bool(ok)

    async def delete(self, episode_id: str) -> bool:
        return bool(await self.redis.delete(self.key(episode_id)))
