"""Re-Plan latency: p50/p95 per request over HTTP (a uvicorn process on loopback), 12 candidates.

    python bench/replan_latency.py [--n 300] [--planner-url http://127.0.0.1:8001]

Three kinds of request, because they cost differently:
  type target    - the target is an ontology type ("CoffeeTable"): every embedding is cached at start-up
  seen text      - free text seen before ("couch"): the text embedding is in the LRU cache
  unseen text    - free text never seen: one MiniLM forward pass per request
Then the same in process (no HTTP), and, for scale: one chat-completions round trip to the test suite's
fake OpenAI-compatible server (the protocol alone, no model), and one planner POST /plan (at
--planner-url if a planner answers there, else a planner process this script starts with its default
backend; the backend that answered is printed).
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import httpx

from robogpt_cli.launcher import StackError, start_service

ROOT = Path(__file__).resolve().parents[1]
CANDIDATES = ["Sofa", "ArmChair", "CoffeeTable", "SideTable", "Television", "RemoteControl", "FloorLamp",
              "Pillow", "Box", "KeyChain", "HousePlant", "GarbageCan"]  # 12, a FloorPlan2xx-like living room
TYPE_TARGETS = ["DiningTable", "Ottoman", "DeskLamp", "Laptop", "Vase", "CellPhone"]
SEEN_TEXT = ["couch", "tv remote", "end table", "trash can", "potted plant", "cushion"]
UNSEEN_WORDS = ["blue", "old", "small", "wooden", "spare", "tall", "round", "red", "second", "dusty"]


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q * (len(xs) - 1)))]


def body(target: str) -> dict:
    return {"target": target, "candidates": [{"object_type": c, "pixels": 100 + i} for i, c in enumerate(CANDIDATES)]}


def unseen(i: int) -> str:
    return f"{UNSEEN_WORDS[i % len(UNSEEN_WORDS)]} {['couch', 'lamp', 'table', 'bin', 'plant'][i % 5]} {i}"


def targets(kind: str, n: int) -> list[str]:
    if kind == "type target":
        return [TYPE_TARGETS[i % len(TYPE_TARGETS)] for i in range(n)]
    if kind == "seen text":
        return [SEEN_TEXT[i % len(SEEN_TEXT)] for i in range(n)]
    return [unseen(i) for i in range(n)]


def start_server(env_extra: dict[str, str]) -> tuple[subprocess.Popen, str]:
    t0 = time.perf_counter()
    proc, url = start_service("replan", env=env_extra)
    print(f"server ready in {time.perf_counter() - t0:.1f} s (model load + ontology embeddings)")
    return proc, url


def bench_http(url: str, n: int) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    with httpx.Client(base_url=url, timeout=30) as http:
        for t in SEEN_TEXT + TYPE_TARGETS:  # warm the connection and the LRU for the "seen" kinds
            http.post("/replan", json=body(t)).raise_for_status()
        for kind in ("type target", "seen text", "unseen text"):
            times = []
            for target in targets(kind, n):
                t0 = time.perf_counter()
                r = http.post("/replan", json=body(target))
                times.append((time.perf_counter() - t0) * 1000)
                r.raise_for_status()
            out[kind] = times
    return out


def bench_in_process(n: int) -> dict[str, list[float]]:
    import torch

    from robogpt_shared.contracts.replan import ReplanRequest
    from robogpt_replan.main import build_service
    from robogpt_replan.settings import ReplanSettings

    torch.set_num_threads(1)
    service = build_service(ReplanSettings())
    asyncio.run(service.warmup())

    async def run() -> dict[str, list[float]]:
        res: dict[str, list[float]] = {}
        for t in SEEN_TEXT:
            await service.replan(ReplanRequest.model_validate(body(t)))
        for kind in ("type target", "seen text", "unseen text"):
            times = []
            for target in targets(kind, n):
                req = ReplanRequest.model_validate(body(target))
                t0 = time.perf_counter()
                await service.replan(req)
                times.append((time.perf_counter() - t0) * 1000)
            res[kind] = times
        return res

    return asyncio.run(run())


def start_planner() -> tuple[subprocess.Popen | None, str | None]:
    """A planner process on loopback with its default backend, if the package is installed."""
    if importlib.util.find_spec("robogpt_planner") is None:
        return None, None
    try:
        return start_service("planner", timeout=60)
    except StackError:
        return None, None


def planner_ready(url: str) -> bool:
    try:
        return httpx.get(f"{url}/readyz", timeout=1).status_code == 200
    except httpx.HTTPError:
        return False


def bench_planner(url: str, n: int) -> tuple[str, list[float]]:
    with httpx.Client(base_url=url, timeout=120) as http:
        times, answer = [], {}
        for _ in range(n + 1):
            t0 = time.perf_counter()
            r = http.post("/plan", json={"instruction": "Put a washed apple in the fridge."})
            times.append((time.perf_counter() - t0) * 1000)
            r.raise_for_status()
            answer = r.json()
    return f"planner POST /plan ({answer.get('backend')} backend, {answer.get('model')})", times[1:]


def bench_fake_chat(n: int) -> tuple[str, list[float]]:
    sys.path.insert(0, str(ROOT))
    from tests.replan.fake_openai import FakeOpenAI

    with FakeOpenAI() as fake, httpx.Client(base_url=fake.base_url, timeout=30) as http:
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            http.post("/chat/completions", json={"model": "fake", "messages": [
                {"role": "user", "content": "Object not found: Desk\nObjects present: DiningTable, Bed"}]})
            times.append((time.perf_counter() - t0) * 1000)
    return "chat-completions round trip to the fake server (protocol only, no model)", times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=300, help="requests per kind")
    ap.add_argument("--planner-url", default=os.environ.get("PLANNER_URL", "http://127.0.0.1:8001"))
    args = ap.parse_args()
    print(f"Re-Plan latency, {len(CANDIDATES)} candidates, {args.n} sequential requests per kind, "
          f"{os.cpu_count()} CPUs, torch threads 1, load average {os.getloadavg()[0]:.1f}")
    proc, url = start_server({})
    try:
        http = bench_http(url, args.n)
    finally:
        proc.terminate()
        proc.wait(10)
    local = bench_in_process(args.n)
    scale = [bench_fake_chat(20)]
    planner, url = (None, args.planner_url) if planner_ready(args.planner_url) else start_planner()
    try:
        if url:
            scale.append(bench_planner(url, 20))
    finally:
        if planner is not None:
            planner.terminate()
            planner.wait(10)
    print(f"{'kind':<14}{'HTTP p50':>10}{'HTTP p95':>10}{'in-proc p50':>13}{'in-proc p95':>13}   (ms)")
    for kind in http:
        print(f"{kind:<14}{pct(http[kind], .5):>10.2f}{pct(http[kind], .95):>10.2f}"
              f"{pct(local[kind], .5):>13.3f}{pct(local[kind], .95):>13.3f}")
    mix = http["type target"] + http["seen text"] + http["unseen text"]
    print(f"all HTTP requests: p50 {statistics.median(mix):.2f} ms, p95 {pct(mix, .95):.2f} ms "
          f"(target p50 <= 10 ms: {'met' if statistics.median(mix) <= 10 else 'NOT met'})")
    base = statistics.median(http["type target"])
    for label, times in scale:
        p50 = statistics.median(times)
        print(f"for scale, {label}: p50 {p50:.2f} ms over {len(times)} calls = {p50 / base:.1f}x a type-target "
              f"re-plan over HTTP")
    if len(scale) == 1:
        print("for scale: no planner reachable or installed")


if __name__ == "__main__":
    main()
