"""Per-step overhead of the service hops: the same agent loop over HTTP (simulator, perception,
planner and Re-Plan each served by uvicorn on a loopback port) against the loop in process.

    python bench/orchestrator_overhead.py [--episodes 4]

Prints ms per low-level step both ways and their ratio. The episodes are ALFRED valid_seen
trajectories with their reference plans (the planner is still asked, so its hop is counted).
"""

from __future__ import annotations

import argparse
import asyncio
import tempfile
import threading
import time
from pathlib import Path

import uvicorn

from robogpt_shared.redis_server import EmbeddedRedis, free_port


def serve(app) -> str:
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="error", lifespan="on"))
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.05)
    return f"http://127.0.0.1:{port}"


async def run(downstream, ids: list[str]) -> tuple[int, float]:
    from robogpt_orchestrator.runner import run_task
    from robogpt_orchestrator.tasks import resolve_task
    from robogpt_shared.contracts.episode import AlfredTask, EpisodeOptions, EpisodeState

    steps, t0 = 0, time.perf_counter()
    for n, tid in enumerate(ids):
        state = EpisodeState(episode_id=f"bench{n}", instruction="bench", task=AlfredTask(trajectory=tid),
                             options=EpisodeOptions(planner_backend="template"))
        task = resolve_task(state.task, [])
        state.instruction = task.annotation or "bench"
        result = await run_task(downstream, state, [])
        steps += result.metrics.steps
    return steps, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=4)
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    from robogpt_shared.alfred import load_split

    ids = sorted(load_split("valid_seen"))[:: max(1, 251 // args.episodes)][: args.episodes]
    redis = EmbeddedRedis(data_dir=Path(tempfile.mkdtemp()), appendonly=False).start()
    try:
        from robogpt_cli.inprocess import InProcessFactory
        from robogpt_orchestrator.agent.downstream import http_downstream

        factory = InProcessFactory(redis.url)
        local = asyncio.run(_inprocess(factory, ids))

        from robogpt_perception.main import create_app as perception_app
        from robogpt_perception.settings import PerceptionSettings
        from robogpt_planner.main import create_app as planner_app
        from robogpt_replan.main import create_app as replan_app
        from robogpt_simulator.main import create_app as simulator_app

        urls = {"simulator_url": serve(simulator_app()), "planner_url": serve(planner_app()),
                "replan_url": serve(replan_app()),
                "perception_url": serve(perception_app(PerceptionSettings(redis_url=redis.url)))}
        time.sleep(2.0)
        remote = asyncio.run(_http(http_downstream(**urls), ids))
    finally:
        redis.stop()
    (ls, lt), (rs, rt) = local, remote
    print(f"in process: {ls} steps in {lt:.1f} s = {1000 * lt / max(ls, 1):.1f} ms/step")
    print(f"over HTTP : {rs} steps in {rt:.1f} s = {1000 * rt / max(rs, 1):.1f} ms/step")
    print(f"ratio HTTP / in process per step: {(rt / max(rs, 1)) / (lt / max(ls, 1)):.2f}")


async def _inprocess(factory, ids):
    return await run(await factory.bundle("gt"), ids)


async def _http(downstream, ids):
    try:
        return await run(downstream, ids)
    finally:
        await downstream.aclose()


if __name__ == "__main__":
    main()
