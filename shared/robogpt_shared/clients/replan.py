"""Typed async client of the Re-Plan service (`POST /replan`, `POST /replan/batch`, `GET /backends`).

Re-Plan is a pure function of its request, so every call is retried on 502/503/504 and
connection errors. Errors come back as the classes of robogpt_shared.contracts.replan
(`UnknownCandidateType`, `ModelNotReady`, `LLMUnavailable`, ...). The in-process client
(robogpt_replan.inprocess.InProcessReplanClient) has the same methods.
"""

from __future__ import annotations

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.replan import (
    ReplanBatchRequest,
    ReplanBatchResponse,
    ReplanRequest,
    ReplanResponse,
)
from robogpt_shared.kit.client import ServiceClient


class ReplanClient(ServiceClient):
    service = "replan"

    async def replan(self, request: ReplanRequest) -> ReplanResponse:
        return await self.request("POST", "/replan", json=request, response_model=ReplanResponse, idempotent=True)

    async def replan_batch(self, request: ReplanBatchRequest) -> ReplanBatchResponse:
        return await self.request(
            "POST", "/replan/batch", json=request, response_model=ReplanBatchResponse, idempotent=True
        )

    async def backends(self) -> BackendListResponse:
        return await self.request("GET", "/backends", response_model=BackendListResponse, idempotent=True)
