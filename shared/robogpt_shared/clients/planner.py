"""Typed async client of the planner service (`POST /plan`, `POST /plan/batch`, `GET /backends`).

Planning is a pure function of the request (greedy decoding by default), so the calls are retried
on 502/503/504 and connection errors. Errors come back as the classes of
robogpt_shared.contracts.planner (`UnknownBackend`, `BackendUnavailable`, `UnplannableInstruction`,
`InvalidModelOutput`) or the kit's generic ones (`InvalidInput`).
"""

from __future__ import annotations

from robogpt_shared.contracts.planner import (
    BackendsResponse,
    PlanBatchRequest,
    PlanBatchResponse,
    PlanRequest,
    PlanResponse,
)
from robogpt_shared.kit.client import ServiceClient


class PlannerClient(ServiceClient):
    service = "planner"

    async def plan(self, request: PlanRequest) -> PlanResponse:
        return await self.request("POST", "/plan", json=request, response_model=PlanResponse, idempotent=True)

    async def plan_batch(self, request: PlanBatchRequest) -> PlanBatchResponse:
        return await self.request(
            "POST", "/plan/batch", json=request, response_model=PlanBatchResponse, idempotent=True
        )

    async def backends(self) -> BackendsResponse:
        return await self.request("GET", "/backends", response_model=BackendsResponse, idempotent=True)
