"""The one interface every Re-Plan strategy implements."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from robogpt_shared.contracts.replan import ReplanStrategy


@dataclass(frozen=True)
class Query:
    """One validated request: candidates are distinct ontology types, in the order first given."""

    target: str
    target_type: str | None
    candidates: tuple[str, ...]
    threshold: float
    pixels: dict[str, int] = field(default_factory=dict)  # the most pixels seen per candidate type


@dataclass(frozen=True)
class Decision:
    replacement: str | None
    similarity: float
    ranked: list[tuple[str, float]]  # every candidate, best first


class ReplanBackend(Protocol):
    name: ReplanStrategy

    async def decide(self, query: Query) -> Decision:
        """Raise the Re-Plan ServiceErrors (robogpt_shared.contracts.replan) when it cannot decide."""
        ...
