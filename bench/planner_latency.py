"""Planner latency over HTTP: p50/p90 per instruction (POST /plan) and batch throughput (POST /plan/batch).

    python bench/planner_latency.py [--backend template] [--n 300] [--batch 256] [--url http://127.0.0.1:8001]

Starts a planner process (uvicorn, loopback) unless --url answers, then sends valid_seen goal
instructions (data/alfred/alfred_valid_seen.jsonl.zst) one at a time, sequentially, and then in
batches. Targets (issue 4): p50 <= 50 ms per instruction, /plan/batch >= 50 instructions/s.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import httpx

from robogpt_cli.launcher import start_service
import zstandard

ROOT = Path(__file__).resolve().parents[1]
VALID_SEEN = ROOT / "data" / "alfred" / "alfred_valid_seen.jsonl.zst"
P50_TARGET_MS = 50.0
BATCH_TARGET_PER_S = 50.0


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q * (len(xs) - 1)))]


def instructions() -> list[str]:
    with VALID_SEEN.open("rb") as fh:
        text = io.TextIOWrapper(zstandard.ZstdDecompressor().stream_reader(fh), encoding="utf-8")
        return [json.loads(line)["instruction"] for line in text if line.strip()]


def ready(url: str) -> bool:
    try:
        return httpx.get(f"{url}/readyz", timeout=1).status_code == 200
    except httpx.HTTPError:
        return False


def start_planner() -> tuple[subprocess.Popen, str]:
    t0 = time.perf_counter()
    proc, url = start_service("planner")
    print(f"planner ready in {time.perf_counter() - t0:.1f} s")
    return proc, url


def bench(url: str, backend: str | None, n: int, batch: int) -> None:
    texts = instructions()
    with httpx.Client(base_url=url, timeout=120) as http:
        extra = {"backend": backend} if backend else {}
        first = http.post("/plan", json={"instruction": texts[0], **extra})
        first.raise_for_status()
        name, model = first.json()["backend"], first.json()["model"]
        times, server = [], []
        for i in range(n):
            t0 = time.perf_counter()
            r = http.post("/plan", json={"instruction": texts[i % len(texts)], **extra})
            times.append((time.perf_counter() - t0) * 1000)
            if r.status_code == 200:
                server.append(r.json()["latency_ms"])
        items = [{"instruction": t} for t in texts]
        done, t0, failed = 0, time.perf_counter(), 0
        for start in range(0, len(items), batch):
            chunk = items[start:start + batch]
            r = http.post("/plan/batch", json={"items": chunk, **extra})
            r.raise_for_status()
            failed += sum(1 for x in r.json()["results"] if x["error"])
            done += len(chunk)
        elapsed = time.perf_counter() - t0
    p50 = statistics.median(times)
    rate = done / elapsed
    print(f"backend {name} ({model}); {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    print(f"POST /plan, {n} sequential valid_seen instructions: p50 {p50:.2f} ms, p90 {pct(times, 0.9):.2f} ms, "
          f"p99 {pct(times, 0.99):.2f} ms (backend time p50 {statistics.median(server):.2f} ms)")
    print(f"  target p50 <= {P50_TARGET_MS:.0f} ms: {'met' if p50 <= P50_TARGET_MS else 'MISSED'} "
          f"({P50_TARGET_MS / p50:.1f}x headroom)")
    print(f"POST /plan/batch, {done} instructions in batches of {batch}: {rate:.0f} instructions/s "
          f"({failed} items answered with an error)")
    print(f"  target >= {BATCH_TARGET_PER_S:.0f}/s: {'met' if rate >= BATCH_TARGET_PER_S else 'MISSED'} "
          f"({rate / BATCH_TARGET_PER_S:.1f}x the target)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--backend", default=None, help="backend to ask (default: the service's default)")
    ap.add_argument("--n", type=int, default=300, help="sequential /plan requests")
    ap.add_argument("--batch", type=int, default=256, help="items per /plan/batch request (max 256)")
    ap.add_argument("--url", default=None, help="an already running planner (else one is started)")
    args = ap.parse_args()
    proc = None
    url = args.url
    if not url or not ready(url):
        proc, url = start_planner()
    try:
        bench(url, args.backend, args.n, args.batch)
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait(timeout=10)


if __name__ == "__main__":
    main()
