"""`robogpt worker`: one episode worker on the Redis Stream (run as many as you like)."""

from __future__ import annotations

import asyncio
import signal

import typer

app = typer.Typer(help="Run an episode worker.", invoke_without_command=True)


@app.callback()
def worker(
    consumer: str = typer.Option("", help="consumer name in the group (default: host-pid)"),
    claim_idle_ms: int = typer.Option(30_000, help="reclaim an episode whose worker is silent this long"),
    heartbeat_s: float = typer.Option(5.0, help="how often a busy worker says it is alive"),
) -> None:
    """Read episodes from the queue and run them on the services named by ORCHESTRATOR_* settings."""
    from robogpt_orchestrator.workerd import run_worker

    stop = asyncio.Event()

    async def main() -> None:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        await run_worker(stop, consumer=consumer, claim_idle_ms=claim_idle_ms, heartbeat_s=heartbeat_s)

    asyncio.run(main())
