"""`robogpt worker`: one episode worker on the Redis Stream (run as many as you like)."""

from __future__ import annotations

import asyncio
import signal

import typer

app = typer.Typer(help="Run an episode worker.", invoke_without_command=True)


@app.callback()
def worker(
    consumer: str = typer.Option("", help="consumer name in the group (default: host-pid)"),
    claim_idle_ms: int = typer.Option(10_000, help="reclaim an episode whose worker is silent this long"),
    heartbeat_s: float = typer.Option(2.0, help="how often a busy worker says it is alive"),
) -> None:
    """Read episodes from the queue and run them on the services named by ORCHESTRATOR_* settings;
    without ORCHESTRATOR_REDIS_URL, on the stack `robogpt up` runs from this state folder (it joins
    it: the stack's addresses and token, and `robogpt down` stops it)."""
    from robogpt_orchestrator.settings import OrchestratorSettings
    from robogpt_orchestrator.workerd import run_worker
    from robogpt_shared.kit.logging import configure_logging

    join_local_stack(consumer)
    configure_logging("worker", OrchestratorSettings().log_level)  # JSON lines, as every service logs

    stop = asyncio.Event()

    async def main() -> None:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
        await run_worker(stop, consumer=consumer, claim_idle_ms=claim_idle_ms, heartbeat_s=heartbeat_s)

    asyncio.run(main())


def join_local_stack(consumer: str) -> bool:
    """Takes the local stack's settings into this process's environment (what is set stays) and
    registers this worker with it; False when there is no running stack or ORCHESTRATOR_REDIS_URL
    points elsewhere."""
    import os

    from robogpt_cli.launcher import join_stack
    from robogpt_shared.stack_state import state_dir
    from robogpt_cli.stack import as_worker_env

    if os.environ.get("ORCHESTRATOR_REDIS_URL"):
        return False
    state = join_stack(state_dir(), f"worker-{consumer or os.getpid()}", os.getpid())
    orchestrator = next((p for p in state.processes if p.name == "orchestrator"), None) if state else None
    if orchestrator is None:
        return False
    for key, value in as_worker_env(orchestrator.env).items():
        os.environ.setdefault(key, value)
    return True
