"""Fixtures every tier shares: a private Redis server for the whole session."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from robogpt_shared.redis_server import EmbeddedRedis


@pytest.fixture(scope="session")
def redis_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EmbeddedRedis]:
    server = EmbeddedRedis(data_dir=tmp_path_factory.mktemp("redis"), appendonly=False).start()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def redis_url(redis_server: EmbeddedRedis) -> str:
    """`redis://127.0.0.1:PORT/0` of a private redis-server; flush your own keys per test."""
    return redis_server.url
