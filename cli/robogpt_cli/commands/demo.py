"""`robogpt demo`: start the stack on free ports, show it working, stop it."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Annotated

import httpx
import typer
from rich.console import Console

from robogpt_cli.commands.stack import _print_table
from robogpt_cli.launcher import StackError, start_stack, stop_stack

console = Console()
DEMO_TASK = {"kind": "alfred", "trajectory": "valid_seen/pick_heat_then_place_in_recep-AppleSliced-None-DiningTable-26"}


def demo(
    instruction: Annotated[str, typer.Option(help="What to ask the robot.")] = "Put a warm slice of apple on the table.",
    timeout: Annotated[float, typer.Option(help="Seconds to wait for the stack.")] = 120.0,
) -> None:
    """Start the whole stack, plan an instruction, queue an episode, and stop everything again."""
    home = Path(tempfile.mkdtemp(prefix="robogpt-demo-"))
    redis_url = os.environ.get("REDIS_URL") or None
    t0 = time.monotonic()
    try:
        with console.status("starting Redis and the five services ..."):
            state = start_stack(home=home, redis_url=redis_url, base_port=0, timeout=timeout)
        console.print(f"[bold green]stack ready in {time.monotonic() - t0:.1f}s[/]")
        _print_table(state)
        urls = state.urls()
        with httpx.Client(timeout=30) as http:
            _show(http, "plan", urls["planner"] + "/plan", {"instruction": instruction})
            _show(http, "episode", urls["orchestrator"] + "/episodes",
                  {"instruction": instruction, "task": DEMO_TASK})
    except StackError as exc:
        console.print(f"[red]demo failed:[/] {exc}")
        raise typer.Exit(1) from exc
    finally:
        stop_stack(home)
        console.print("stack stopped")


def _show(http: httpx.Client, label: str, url: str, body: dict) -> dict:
    r = http.post(url, json=body)
    console.rule(f"{label}: POST {url.split('/', 3)[-1]} → {r.status_code}")
    data = r.json()
    if label == "plan" and r.is_success:
        for i, step in enumerate(data.get("plan", []), 1):
            console.print(f"  {i:2d}. {step['action']} {step['object']}")
        console.print(f"  backend={data.get('backend')} model={data.get('model')} latency={data.get('latency_ms')} ms")
    else:
        console.print_json(data=data)
    return data
