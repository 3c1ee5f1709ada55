"""`GET /backends` of the perception, simulator and Re-Plan services: what is registered, and why a
backend cannot be built here (the planner's richer `BackendsResponse` carries the same fields)."""

from __future__ import annotations

from robogpt_shared.contracts.base import Contract


class BackendEntry(Contract):
    name: str
    installed: bool  # its modules import here
    reason: str | None = None  # why not, when not
    summary: str = ""


class BackendListResponse(Contract):
    backends: list[BackendEntry]
    active: str  # the backend this process serves with
