"""The lifecycle half of a planner backend, for fakes in tests: warm at once, always ready."""

from __future__ import annotations


class AlwaysReady:
    name, model = "fake", "fake@0"

    async def warmup(self) -> None:
        return None

    def is_ready(self) -> bool:
        return True

    def not_ready_reason(self) -> str | None:
        return None
