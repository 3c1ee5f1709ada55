"""The planner's logic (no FastAPI): pick a backend, plan, time it, answer with the contract."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Mapping

from robogpt_shared.contracts.planner import (
    BackendInfo,
    BackendUnavailable,
    PlanBatchItem,
    PlanBatchRequest,
    PlanBatchResponse,
    PlanItemError,
    PlanRequest,
    PlanResponse,
    UnknownBackend,
)
from robogpt_shared.kit.errors import ServiceError

from robogpt_planner.backends.base import BackendPlan, PlannerBackend
from robogpt_planner.metrics import PlannerMetrics

log = logging.getLogger("robogpt.planner")
FALLBACK = "template"


class Batcher:
    """Concurrent `/plan` requests to one backend, planned together: while a batch is in the
    backend, the requests that arrive wait and go in the next `plan_batch` (up to `max_batch`). A
    request that finds the backend idle goes at once, alone, through `plan`: it waits for nobody."""

    def __init__(self, backend: PlannerBackend, max_batch: int) -> None:
        self.backend = backend
        self.max_batch = max_batch
        self._waiting: list[tuple[PlanRequest, asyncio.Future]] = []
        self._busy = False

    async def plan(self, request: PlanRequest) -> tuple[BackendPlan, int]:
        """The plan and the size of the batch it went in."""
        future = asyncio.get_running_loop().create_future()
        self._waiting.append((request, future))
        if not self._busy:
            self._busy = True
            asyncio.get_running_loop().create_task(self._drain())
        return await future

    async def _drain(self) -> None:
        try:
            while self._waiting:
                batch, self._waiting = self._waiting[:self.max_batch], self._waiting[self.max_batch:]
                try:
                    if len(batch) == 1:
                        results: list = [await _one(self.backend, batch[0][0])]
                    else:
                        results = await self.backend.plan_batch([r for r, _ in batch])
                except Exception as exc:  # noqa: BLE001 - every waiter hears of it, the loop goes on
                    results = [exc] * len(batch)
                for (_, future), result in zip(batch, results, strict=True):
                    if future.done():
                        continue  # its request was cancelled (client gone)
                    if isinstance(result, BaseException):
                        future.set_exception(result)
                    else:
                        future.set_result((result, len(batch)))
        finally:
            self._busy = False


async def _one(backend: PlannerBackend, request: PlanRequest) -> BackendPlan | ServiceError:
    try:
        return await backend.plan(request)
    except ServiceError as exc:
        return exc


class PlannerService:
    """Holds the registered backends; `default` is used when a request names none.

    If the default backend's warm-up fails (e.g. the robo weights are absent), requests without a
    backend go to `template` instead, and `/backends` says why. Concurrent `plan` calls to one
    backend are micro-batched (`Batcher`; `micro_batch` <= 1 plans each alone).
    """

    def __init__(
        self, backends: Mapping[str, PlannerBackend], default: str, metrics: PlannerMetrics | None = None,
        *, micro_batch: int = 64,
    ) -> None:
        if default not in backends:
            raise ValueError(f"default backend {default!r} is not registered ({sorted(backends)})")
        self.backends = dict(backends)
        self._default = default
        self._failed: dict[str, str] = {}
        self._warmed = asyncio.Event()
        self.metrics = metrics or PlannerMetrics()
        self.batchers = {name: Batcher(b, micro_batch) for name, b in self.backends.items()} if micro_batch > 1 else {}

    # --- lifecycle -----------------------------------------------------------------------------

    async def warmup(self) -> None:
        """Warm every backend concurrently; a backend that fails stays registered but not ready."""

        async def one(name: str, backend: PlannerBackend) -> None:
            try:
                await backend.warmup()
            except Exception as exc:  # noqa: BLE001  (a backend failure is reported, never fatal to the service)
                self._failed[name] = str(exc) or type(exc).__name__
                log.warning("backend not ready", extra={"fields": {"backend": name, "reason": self._failed[name]}})

        await asyncio.gather(*(one(n, b) for n, b in self.backends.items()))
        self._warmed.set()

    @property
    def warmed_up(self) -> bool:
        """Whether `warmup()` has run: every backend warmed, or failed and said why."""
        return self._warmed.is_set()

    async def aclose(self) -> None:
        for backend in self.backends.values():
            close = getattr(backend, "aclose", None)  # optional: backends holding connections
            if close is not None:
                await close()

    @property
    def default(self) -> str:
        if self._default in self._failed and FALLBACK in self.backends and FALLBACK not in self._failed:
            return FALLBACK
        return self._default

    async def ready(self) -> None:
        """Readiness: warm-up done and the default backend can plan."""
        if not self._warmed.is_set():
            raise RuntimeError("warming up backends")
        backend = self.backends[self.default]
        if not backend.is_ready():
            raise RuntimeError(f"default backend {self.default!r} not ready: {self._reason(self.default)}")

    def _reason(self, name: str) -> str:
        return self._failed.get(name) or self.backends[name].not_ready_reason() or "not ready"

    def info(self) -> list[BackendInfo]:
        default = self.default
        return [
            BackendInfo(
                name=name,
                model=b.model,
                ready=b.is_ready(),
                default=name == default,
                detail=None if b.is_ready() else self._reason(name),
            )
            for name, b in self.backends.items()
        ]

    # --- planning ------------------------------------------------------------------------------

    def backend(self, name: str | None) -> PlannerBackend:
        name = name or self.default
        backend = self.backends.get(name)
        if backend is None:
            raise UnknownBackend(
                f"unknown backend {name!r}", detail={"backend": name, "available": sorted(self.backends)}
            )
        if not backend.is_ready():
            raise BackendUnavailable(f"backend {name!r} is not ready: {self._reason(name)}", detail={"backend": name})
        return backend

    async def plan(self, request: PlanRequest) -> PlanResponse:
        backend = self.backend(request.backend)
        batcher = self.batchers.get(request.backend or self.default)
        start = time.perf_counter()
        try:
            result, n = await batcher.plan(request) if batcher is not None else (await backend.plan(request), 1)
        except ServiceError as exc:
            self.metrics.observe(backend.name, exc.code)
            raise
        response = _response(backend, result, start, n)
        self.metrics.observe(backend.name, "ok", response.latency_ms / 1000)
        return response

    async def plan_batch(self, batch: PlanBatchRequest) -> PlanBatchResponse:
        start = time.perf_counter()
        items = [r if r.backend or not batch.backend else r.model_copy(update={"backend": batch.backend})
                 for r in batch.items]
        results: list[PlanBatchItem | None] = [None] * len(items)
        groups: dict[str, list[int]] = {}
        for i, r in enumerate(items):
            groups.setdefault(r.backend or self.default, []).append(i)
        for name, idx in groups.items():
            try:
                backend = self.backend(name)
            except ServiceError as exc:
                for i in idx:
                    results[i] = _error_item(exc)
                continue
            group_start = time.perf_counter()
            try:
                planned = await backend.plan_batch([items[i] for i in idx])
            except ServiceError as exc:
                planned = [exc] * len(idx)
            for i, p in zip(idx, planned, strict=True):
                if isinstance(p, ServiceError):
                    self.metrics.observe(backend.name, p.code)
                    results[i] = _error_item(p)
                else:
                    response = _response(backend, p, group_start, len(idx))
                    self.metrics.observe(backend.name, "ok", response.latency_ms / 1000)
                    results[i] = PlanBatchItem(result=response)
        return PlanBatchResponse(
            results=[r for r in results if r is not None], latency_ms=(time.perf_counter() - start) * 1000
        )


def _response(backend: PlannerBackend, result: BackendPlan, start: float, n: int) -> PlanResponse:
    """`latency_ms` is the backend's time per instruction (the group's time / n in a batch)."""
    return PlanResponse(
        subgoals=result.subgoals,
        plan=result.steps,
        backend=backend.name,
        model=backend.model,
        latency_ms=(time.perf_counter() - start) * 1000 / n,
    )


def _error_item(exc: ServiceError) -> PlanBatchItem:
    return PlanBatchItem(error=PlanItemError(code=exc.code, message=exc.message, status=exc.status))
