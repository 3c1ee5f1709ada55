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
DEMO_TRAJECTORY = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"


def demo(
    instruction: Annotated[str, typer.Option(help="What to ask the robot.")] = (
        "Put the soap bottle in the cabinet under the sink."),
    trajectory: Annotated[str, typer.Option(help="The shipped ALFRED trajectory the episode runs in.")] = DEMO_TRAJECTORY,
    timeout: Annotated[float, typer.Option(help="Seconds to wait for the stack.")] = 120.0,
    episode_timeout: Annotated[float, typer.Option(help="Seconds to wait for the episode.")] = 300.0,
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
            created = _show(http, "episode", urls["orchestrator"] + "/episodes",
                            {"instruction": instruction, "task": {"kind": "alfred", "trajectory": trajectory},
                             "options": {"planner_backend": "robo"}})
            final = _follow(http, urls["orchestrator"], created["episode_id"], episode_timeout)
        if final.get("status") != "succeeded":
            raise typer.Exit(2)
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


def _follow(http: httpx.Client, orchestrator: str, episode_id: str, timeout: float) -> dict:
    """Print the episode's progress, as the stack's worker runs it, until it ends."""
    console.rule(f"episode {episode_id}")
    deadline, last, data = time.monotonic() + timeout, None, {}
    while time.monotonic() < deadline:
        data = http.get(f"{orchestrator}/episodes/{episode_id}").json()
        sub = data.get("current_subgoal")
        line = (data.get("status"), sub and f"{sub['action']} {sub['object']}", data.get("steps_taken"))
        if line != last:
            step = f"subgoal {data.get('step_index', 0) + 1}/{len(data.get('plan') or [])}: {line[1]}" if sub else ""
            console.print(f"  ({line[0]}) {step}  steps={line[2]} failed={data.get('failed_actions')} "
                          f"re-plans={len(data.get('replans') or [])}")
            last = line
        if data.get("status") in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.5)
    console.rule("result")
    if data.get("plan"):
        console.print("plan: " + ", ".join(f"{p['action']} {p['object']}" for p in data["plan"]))
    console.print_json(data={"status": data.get("status"), "metrics": data.get("metrics"),
                             "failure": data.get("failure"), "replans": data.get("replans")})
    return data
