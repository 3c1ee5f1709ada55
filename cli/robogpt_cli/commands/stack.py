"""`robogpt up`, `down`, `status`: the local stack."""

from __future__ import annotations

import json
import os
import signal
import time
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from robogpt_cli.launcher import (
    StackError,
    pid_alive,
    readiness,
    start_stack,
    start_supervisor,
    stop_stack,
)
from robogpt_shared.stack_state import StackState, state_dir
from robogpt_cli.supervise import supervise

console = Console(stderr=True)


def up(
    detach: Annotated[bool, typer.Option("--detach", "-d", help="Return once ready; stop later with `robogpt down`.")] = False,
    base_port: Annotated[int | None, typer.Option(help="Orchestrator port; the others follow (+1..+4). 0: free ports.")] = None,
    timeout: Annotated[float, typer.Option(help="Seconds to wait for every /readyz.")] = 60.0,
    workers: Annotated[int, typer.Option(min=0, max=16, help="Episode workers to start.")] = 1,
) -> None:
    """Start Redis, the five services and the episode workers on loopback; wait until every /readyz passes."""
    home = state_dir()
    redis_url = os.environ.get("REDIS_URL") or None
    t0 = time.monotonic()
    with console.status("starting Redis and the services ..."):
        try:
            state = start_stack(
                home=home, redis_url=redis_url, base_port=base_port, timeout=timeout, workers=workers,
                on_ready=lambda name, s: console.print(f"  [green]ready[/] {name} after {s:.1f}s"),
            )
        except StackError as exc:
            console.print(f"[red]start failed:[/] {exc}")
            raise typer.Exit(1) from exc
    elapsed = time.monotonic() - t0
    _print_table(state)
    console.print(f"[bold green]all ready in {elapsed:.1f}s[/]  (state: {home})")
    print(json.dumps({"ready_s": round(elapsed, 2), "urls": state.urls(), "redis_url": state.redis_url}))
    if detach:
        pid = start_supervisor(home)
        console.print(f"supervisor pid {pid} restarts what exits (Redis on its port, workers and services "
                      "with backoff); `robogpt down` stops it all")
        return
    console.print("Ctrl-C stops the stack; a process that exits is started again.")
    stop = {"now": False}

    def _stop(*_: object) -> None:
        stop["now"] = True

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    try:
        supervise(home, lambda: stop["now"],
                  on_restart=lambda name, pid: console.print(f"[yellow]restarted[/] {name} (pid {pid})"))
    finally:
        stopped = stop_stack(home, state)
        console.print(f"stopped {len(stopped)} processes")


def down() -> None:
    """Stop the stack started from this state folder; leaves no process behind."""
    home = state_dir()
    stopped = stop_stack(home)
    console.print(f"stopped: {', '.join(stopped) if stopped else 'nothing was running'}")


def status(as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False) -> None:
    """Report each process of the stack: alive, ready, URL. Exit 1 unless all are ready."""
    home = state_dir()
    state = StackState.load(home)
    if state is None:
        if as_json:
            print(json.dumps({"running": False, "services": {}}))
        else:
            console.print("no stack running from", home)
        raise typer.Exit(1)
    report = {}
    for p in state.processes:
        alive = pid_alive(p.pid)
        ready = alive and (not p.url.startswith("http") or readiness(p.url)[0])
        report[p.name] = {"pid": p.pid, "url": p.url, "alive": alive, "ready": ready}
    all_ready = all(r["ready"] for r in report.values())
    if as_json:
        print(json.dumps({"running": True, "all_ready": all_ready, "services": report}))
    else:
        _print_table(state, report)
    if not all_ready:
        raise typer.Exit(1)


def _print_table(state: StackState, report: dict | None = None) -> None:
    table = Table(title="RoboGPT stack")
    for col in ("service", "url", "pid", "state"):
        table.add_column(col)
    for p in state.processes:
        r = (report or {}).get(p.name)
        label = "ready" if r is None else ("ready" if r["ready"] else ("up, not ready" if r["alive"] else "exited"))
        table.add_row(p.name, p.url, str(p.pid), label)
    console.print(table)
