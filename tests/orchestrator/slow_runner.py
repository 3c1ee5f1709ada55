"""A deterministic runner for the queue tests: `steps` steps of `delay` seconds, then success.

Run as a script it is a worker process: `python slow_runner.py REDIS_URL PREFIX CONSUMER CLAIM_MS`.
"""

from __future__ import annotations

import asyncio
import sys

from robogpt_shared.contracts.episode import EpisodeMetrics, EpisodeState, EpisodeStatus, StepRecord
from robogpt_orchestrator.worker import RunContext


class SlowRunner:
    def __init__(self, steps: int = 5, delay: float = 0.05, fail_at: int | None = None) -> None:
        self.steps, self.delay, self.fail_at = steps, delay, fail_at
        self.started: list[str] = []

    async def run(self, state: EpisodeState, ctx: RunContext) -> EpisodeState:
        self.started.append(state.episode_id)
        for i in range(self.steps):
            await ctx.check_cancelled()
            if i == self.fail_at:
                raise RuntimeError("the arm fell off")
            await asyncio.sleep(self.delay)
            await ctx.record_step(StepRecord(index=i, action="MoveAhead", success=True))

            def bump(s: EpisodeState) -> EpisodeState:
                s.steps_taken += 1
                return s

            state = await ctx.update(bump)
        state.status = EpisodeStatus.SUCCEEDED
        state.metrics = EpisodeMetrics(success=True, goal_conditions_met=1, goal_conditions_total=1,
                                       steps=state.steps_taken)
        return state


async def _main(url: str, prefix: str, consumer: str, claim_ms: int) -> None:
    import redis.asyncio as aioredis

    from robogpt_shared.store import EpisodeStore
    from robogpt_orchestrator.worker import Worker, WorkerConfig

    store = EpisodeStore(aioredis.Redis.from_url(url), prefix=prefix)
    worker = Worker(store, SlowRunner(steps=40, delay=0.1),
                    WorkerConfig(consumer=consumer, claim_idle_ms=claim_ms, heartbeat_s=0.2, block_ms=200))
    print("ready", flush=True)
    await worker.run_forever(asyncio.Event())


if __name__ == "__main__":
    asyncio.run(_main(sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])))
