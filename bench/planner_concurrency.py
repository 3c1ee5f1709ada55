"""Many clients at once against one planner: micro-batching on (the default) and off, side by side.

    python bench/planner_concurrency.py [--clients 200] [--alone 40] [--backend robo]

Starts the planner twice (PLANNER_MICRO_BATCH=64, then 0), each on a free loopback port. For each:
`--alone` sequential POST /plan (one request alone: the latency a single client sees), then
`--clients` concurrent POST /plan (valid_seen goal instructions, one per client, all sent at once):
plans per second, p50 and p99 latency. Prints both and their ratios, against the targets (issue 21):
>= 60 plans/s and p99 <= 4 s with 200 clients on 2 cores, a request alone no slower than without.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import time

import httpx

from robogpt_cli.launcher import start_service

from planner_latency import instructions, pct  # noqa: E402 - bench/ is run as a folder of scripts

RATE_TARGET = 60.0
P99_TARGET_S = 4.0


def alone(url: str, texts: list[str], n: int, extra: dict) -> float:
    with httpx.Client(base_url=url, timeout=60) as http:
        http.post("/plan", json={"instruction": texts[0], **extra}).raise_for_status()
        times = []
        for i in range(n):
            t0 = time.perf_counter()
            http.post("/plan", json={"instruction": texts[i], **extra}).raise_for_status()
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


async def crowd(url: str, texts: list[str], clients: int, extra: dict) -> tuple[float, float, float, int]:
    limits = httpx.Limits(max_connections=clients, max_keepalive_connections=clients)
    async with httpx.AsyncClient(base_url=url, timeout=120, limits=limits) as http:
        async def one(text: str) -> tuple[float, int]:
            t0 = time.perf_counter()
            r = await http.post("/plan", json={"instruction": text, **extra})
            return time.perf_counter() - t0, r.status_code

        t0 = time.perf_counter()
        done = await asyncio.gather(*(one(texts[i % len(texts)]) for i in range(clients)))
        wall = time.perf_counter() - t0
    times = [t for t, _ in done]
    failed = sum(1 for _, status in done if status != 200)
    return clients / wall, statistics.median(times), pct(times, 0.99), failed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clients", type=int, default=200)
    ap.add_argument("--alone", type=int, default=40)
    ap.add_argument("--backend", default=None, help="backend to ask (default: the service's default)")
    args = ap.parse_args()
    texts = instructions()
    extra = {"backend": args.backend} if args.backend else {}
    figures = {}
    for label, batch in (("micro-batching on", "64"), ("micro-batching off", "0")):
        proc, url = start_service("planner", env={"PLANNER_MICRO_BATCH": batch})
        try:
            single = alone(url, texts, args.alone, extra)
            asyncio.run(crowd(url, texts[-50:], 20, extra))  # warm the connection paths
            figures[label] = (single, *asyncio.run(crowd(url, texts, args.clients, extra)))
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    print(f"{os.cpu_count()} CPUs; {args.clients} concurrent clients; backend {args.backend or 'default'}")
    for label, (single, rate, p50, p99, failed) in figures.items():
        print(f"  {label:19s}: alone p50 {1000 * single:6.1f} ms | {args.clients} at once: {rate:6.1f} plans/s, "
              f"p50 {p50:5.2f} s, p99 {p99:5.2f} s, {failed} not 200")
    on, off = figures["micro-batching on"], figures["micro-batching off"]
    print(f"  ratios on/off: rate {on[1] / off[1]:.2f}x, p99 {on[3] / off[3]:.2f}x, alone {on[0] / off[0]:.2f}x")
    print(f"  targets: >= {RATE_TARGET:.0f} plans/s {'met' if on[1] >= RATE_TARGET else 'MISSED'}; "
          f"p99 <= {P99_TARGET_S:.0f} s {'met' if on[3] <= P99_TARGET_S else 'MISSED'}; "
          f"alone no slower {'met' if on[0] <= off[0] * 1.1 else 'MISSED'} (within 10 %)")


if __name__ == "__main__":
    main()
