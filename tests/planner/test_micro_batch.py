"""Concurrent /plan requests are planned together (PlannerService's Batcher), alone ones at once."""

from __future__ import annotations

import asyncio


from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import PlanRequest, UnplannableInstruction

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.service import PlannerService
from tests.planner.fake_backend import AlwaysReady


class Recording(AlwaysReady):
    """A backend that takes 50 ms per call, records how it was called, and refuses 'hello'."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, int]] = []

    def _answer(self, request: PlanRequest):
        if request.instruction == "hello":
            return UnplannableInstruction("no task in that")
        return BackendPlan(steps=[PlanStep(action="Navigate", object="Apple")], subgoals=[request.instruction])

    async def plan(self, request: PlanRequest) -> BackendPlan:
        self.calls.append(("plan", 1))
        await asyncio.sleep(0.05)
        answer = self._answer(request)
        if isinstance(answer, Exception):
            raise answer
        return answer

    async def plan_batch(self, requests):
        self.calls.append(("batch", len(requests)))
        await asyncio.sleep(0.05)
        return [self._answer(r) for r in requests]


async def test_concurrent_requests_share_batches_and_each_gets_its_own_answer():
    backend = Recording()
    service = PlannerService({"fake": backend}, default="fake", micro_batch=8)
    await service.warmup()
    words = [f"go to Thing{i}" for i in range(20)] + ["hello"]
    results = await asyncio.gather(*(service.plan(PlanRequest(instruction=w)) for w in words),
                                   return_exceptions=True)
    assert [r.subgoals[0] for r in results[:20]] == words[:20]
    assert isinstance(results[20], UnplannableInstruction)  # one item's error is that request's alone
    assert [n for _, n in backend.calls] == [8, 8, 5]  # all arrived at once: three batches, not 21 calls


async def test_a_request_alone_is_not_held_back_and_off_means_one_call_each():
    backend = Recording()
    service = PlannerService({"fake": backend}, default="fake", micro_batch=0)
    await asyncio.gather(*(service.plan(PlanRequest(instruction=f"go to T{i}")) for i in range(3)))
    assert backend.calls == [("plan", 1)] * 3
    on = PlannerService({"fake": Recording()}, default="fake")
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    await on.plan(PlanRequest(instruction="go to Sink"))
    assert loop.time() - t0 < 0.09  # the backend's 50 ms, no waiting for company


async def test_a_backend_crash_reaches_every_waiter_and_the_batcher_goes_on():
    class Crashing(Recording):
        async def plan_batch(self, requests):
            raise RuntimeError("the GPU fell off")

    backend = Crashing()
    service = PlannerService({"fake": backend}, default="fake")
    results = await asyncio.gather(*(service.plan(PlanRequest(instruction=f"go to T{i}")) for i in range(4)),
                                   return_exceptions=True)
    assert all(isinstance(r, RuntimeError) for r in results)
    assert (await service.plan(PlanRequest(instruction="go to Sink"))).subgoals == ["go to Sink"]
