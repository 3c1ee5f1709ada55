"""Where an evaluation episode's time goes, and what the in-process frame memory saves.

    python bench/eval_speed.py [--episodes 40] [--ablation gt-perception]

Runs the same episodes (an even sample of valid_seen across task types, every annotation) in one
process, as one `robogpt eval episodes` worker does, twice: with the in-process frame memory
(`geometry.RECENT`: a frame the simulator encoded decodes from memory) and without it. Prints the
mean seconds per episode both ways and their ratio, the split of one episode's time (render, frame
encode, frame decode, perception backend, map update, map store in Redis, map reads, planner,
Re-Plan, the rest: the agent's own logic, validation, the event loop), and what that makes of
valid_seen's 820 episodes with 2 workers (one worker's time x 820 / 2: two workers on two cores run
a little slower each, so the full run's own wall clock is the figure README states).
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from collections import defaultdict
from pathlib import Path

SPENT: dict[str, float] = defaultdict(float)


def timed(owner, name: str, bucket: str) -> None:
    """Wrap owner.name (sync or async) so its wall time adds to SPENT[bucket]."""
    import inspect

    fn = getattr(owner, name)
    if inspect.iscoroutinefunction(fn):
        @functools.wraps(fn)
        async def wrapper(*a, **k):
            t = time.perf_counter()
            try:
                return await fn(*a, **k)
            finally:
                SPENT[bucket] += time.perf_counter() - t
    else:
        @functools.wraps(fn)
        def wrapper(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                SPENT[bucket] += time.perf_counter() - t
    setattr(owner, name, wrapper)


def instrument() -> None:
    from robogpt_perception import service as perception_service
    from robogpt_perception.backends.gt import GroundTruthBackend
    from robogpt_perception.backends.learned import LearnedBackend
    from robogpt_perception.semantic_map import SemanticMap
    from robogpt_perception.store import RedisMapStore
    from robogpt_planner.service import PlannerService
    from robogpt_replan.service import ReplanService
    from robogpt_shared import geometry
    from robogpt_simulator import observe, render

    from robogpt_orchestrator.agent import held
    from robogpt_orchestrator.agent.navigation import MapView

    timed(render, "render_frames", "render")
    for mod in (observe, held):
        for fn in ("encode_rgb", "encode_depth", "encode_segmentation"):
            if hasattr(mod, fn):
                timed(mod, fn, "frame encode")
    for mod in (geometry, held):
        for fn in ("decode_rgb", "decode_depth", "decode_segmentation"):
            if hasattr(mod, fn):
                timed(mod, fn, "frame decode")
    timed(GroundTruthBackend, "perceive", "perception backend")
    timed(LearnedBackend, "perceive", "perception backend")
    timed(perception_service.PerceptionService, "_apply", "map update")
    timed(RedisMapStore, "load", "map store (Redis)")
    timed(RedisMapStore, "save", "map store (Redis)")
    timed(SemanticMap, "blobs", "map reads")
    timed(MapView, "from_response", "map reads")
    timed(PlannerService, "plan", "planner")
    timed(ReplanService, "replan", "Re-Plan")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--ablation", default="gt-perception")
    args = ap.parse_args()
    from robogpt_shared import geometry
    from robogpt_shared.redis_server import EmbeddedRedis, free_port

    from robogpt_cli import evaluation as ev

    items = ev.sample(list(ev.load_items([], "valid_seen")), limit=args.episodes)
    redis = EmbeddedRedis(Path(tempfile.mkdtemp()), port=free_port(), appendonly=False).start()
    try:
        ev._init(redis.url)
        instrument()
        ev.run_item(items[0], args.ablation)  # models load, caches fill: not timed
        size = geometry.RECENT.size
        wall: dict[str, float] = {}
        split: dict[str, dict[str, float]] = {}
        for label, memo in (("frame memory on", size), ("frame memory off", 0)):
            geometry.RECENT.size = memo
            geometry.RECENT.clear()
            SPENT.clear()
            t = time.perf_counter()
            for it in items:
                ev.run_item(it, args.ablation)
            wall[label] = (time.perf_counter() - t) / len(items)
            split[label] = {k: v / len(items) for k, v in SPENT.items()}
        geometry.RECENT.size = size
    finally:
        redis.stop()
    print(f"{len(items)} valid_seen episodes (all annotations, even across task types), ablation {args.ablation}, "
          "one process")
    for label, s in wall.items():
        print(f"  {label:17s}: {s:.3f} s per episode; 820 episodes with 2 workers ~ {820 * s / 2 / 60:.1f} min")
    print(f"  ratio on / off: {wall['frame memory on'] / wall['frame memory off']:.3f}")
    for label, s in split.items():
        total = wall[label]
        print(f"split of one episode, {label} ({total:.3f} s):")
        for k, v in sorted(s.items(), key=lambda kv: -kv[1]):
            print(f"  {k:20s} {1000 * v:7.1f} ms  {100 * v / total:5.1f} %")
        rest = total - sum(s.values())
        print(f"  {'the rest':20s} {1000 * rest:7.1f} ms  {100 * rest / total:5.1f} %")


if __name__ == "__main__":
    main()
