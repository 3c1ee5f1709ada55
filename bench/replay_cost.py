"""What a replay costs: `python bench/replay_cost.py [--tasks N] [--simulator-url URL]`.

Replays the expert actions of the first N valid_seen trajectories as recorded steps (in process, or
over HTTP against a running simulator service) and prints, as JSON: ms per replayed step going
forward, ms for a kept frame, ms to jump back to the middle (a reset and k steps), and the bytes a
kept frame holds.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import time

from robogpt_orchestrator.web.replay import ReplayCache
from robogpt_shared.alfred import load_split
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.contracts.episode import AlfredTask, StepRecord
from robogpt_simulator.inprocess import InProcessSimulatorClient


class _Expert:
    def __init__(self, tid: str, row: dict) -> None:
        self.key, self.task, self.seed, self.data_dirs = tid, AlfredTask(trajectory=tid), 0, []
        self.recs = []
        for i, low in enumerate(row["plan"]["low_actions"]):
            api = low["api_action"]
            obj = api.get("receptacleObjectId") if api["action"] == "PutObject" else api.get("objectId")
            self.recs.append(StepRecord(index=i, action=api["action"], object_id=obj, success=True))

    async def count(self) -> int:
        return len(self.recs)

    async def records(self, start: int, stop: int):
        return self.recs[start:stop]


async def measure(tasks: int, simulator_url: str | None) -> dict:
    sim = SimulatorClient(simulator_url, timeout=30) if simulator_url else InProcessSimulatorClient()
    cache = ReplayCache(sim, kept_frames=1000)
    forward, kept, back, sizes = [], [], [], []
    for tid, row in sorted(load_split("valid_seen").items())[:tasks]:
        source = _Expert(tid, row)
        n = len(source.recs)
        t = time.perf_counter()
        await cache.frame(source, n)
        forward.append((time.perf_counter() - t) * 1000 / n)
        t = time.perf_counter()
        frame, session = await cache.frame(source, n // 2)
        kept.append((time.perf_counter() - t) * 1000)
        sizes.extend(len(f.rgb) + len(f.depth) + len(f.segmentation) for f in session.kept.values())
        session.kept.clear()  # force a reset: the cost of scrubbing back past what is kept
        t = time.perf_counter()
        await cache.frame(source, n // 2)
        back.append(((time.perf_counter() - t) * 1000, n // 2))
    await cache.aclose()
    return {"tasks": tasks, "over": simulator_url or "in-process",
            "ms_per_replayed_step": round(statistics.median(forward), 2),
            "ms_kept_frame": round(statistics.median(kept), 3),
            "ms_jump_back_to_middle": round(statistics.median(b[0] for b in back), 1),
            "median_middle_step": statistics.median(b[1] for b in back),
            "kept_frame_bytes": int(statistics.median(sizes))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=5)
    parser.add_argument("--simulator-url", default=None)
    args = parser.parse_args()
    print(json.dumps(asyncio.run(measure(args.tasks, args.simulator_url))))


if __name__ == "__main__":
    main()
