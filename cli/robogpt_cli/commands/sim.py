"""`robogpt sim replay`: replay ALFRED expert low-level actions in the built-in simulator."""

from __future__ import annotations

import json
from pathlib import Path

import typer

app = typer.Typer(help="The built-in household simulator.", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """The built-in household simulator (ALFRED floor plans, AI2-THOR actions)."""


@app.command("replay")
def replay(
    paths: list[Path] = typer.Argument(  # noqa: B008
        None, help="traj_data.json files, folders of them, .tar.zst archives of them, or data/alfred_traj/*.jsonl.zst"),
    split: list[str] = typer.Option(  # noqa: B008
        [], "--split", help="a shipped split (valid_seen, unseen_dev, unseen_test, train_sample500); repeatable"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object (per-file results + summary)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="print only failures and the summary"),
) -> None:
    """Replay each trajectory's expert `plan.low_actions` from its initial state; report success and
    the failures by cause, per input and in total: {"total", "success", "by_failure_cause"}."""
    from rich.console import Console
    from robogpt_simulator.backends.builtin import BuiltinSimulator
    from robogpt_shared.alfred import DEFAULT_DIR, SPLITS, iter_traj_files
    from robogpt_simulator.replay import as_dict, summarise
    from robogpt_simulator.replay import replay as run_replay

    console = Console(stderr=as_json)
    unknown = [s for s in split if s not in SPLITS]
    if unknown or not (paths or split):
        console.print(f"[red]give PATH... or --split {'/'.join(SPLITS)}[/red]" +
                      (f" (unknown: {', '.join(unknown)})" if unknown else ""))
        raise typer.Exit(2)
    paths = [*(paths or []), *(DEFAULT_DIR / SPLITS[s] for s in split)]
    sim = BuiltinSimulator(render=False)
    results, per_input = [], {}
    for path in paths:
        if not path.exists():
            console.print(f"[red]no such file or folder: {path}[/red]")
            raise typer.Exit(2)
        mine = []
        for name, traj in iter_traj_files(path):
            result = run_replay(traj, name, sim)
            mine.append(result)
            if not as_json and (not quiet or not result.success):
                mark = "[green]ok[/green]  " if result.success else "[red]FAIL[/red]"
                console.print(f"{mark} {name}  steps={result.steps}" + (f"  cause={result.cause}" if result.cause else ""))
        per_input[str(path)] = summarise(mine)
        results += mine
    summary = summarise(results)
    if as_json:
        typer.echo(json.dumps({"results": [as_dict(r) for r in results], "per_input": per_input,
                               "summary": summary}, indent=1))
    else:
        if len(per_input) > 1:
            for name, s in per_input.items():
                console.print(f"{name}: {s['success']}/{s['total']} ({s['success_rate']:.1%})")
        console.print_json(json.dumps(summary))


@app.command("topdown")
def topdown(
    trajectory: str = typer.Argument(..., help="a shipped trajectory id (valid_seen/<task>/<trial>) or a traj_data.json"),
    out: Path = typer.Option(Path("topdown.png"), help="where the PNG goes"),  # noqa: B008
    replay_expert: bool = typer.Option(False, "--replay", help="draw the state after the expert's actions"),
) -> None:
    """Draw a top-down PNG of an episode's scene: reachable cells, object boxes, the agent."""
    from robogpt_shared.contracts.simulator import ResetRequest
    from robogpt_simulator.backends.builtin import BuiltinSimulator
    from robogpt_simulator.replay import to_action
    from robogpt_simulator.topdown import topdown_png

    sim = BuiltinSimulator(render=False)
    path = Path(trajectory)
    opts = (ResetRequest(traj_data=json.loads(path.read_text()), render=False) if path.is_file()
            else ResetRequest(trajectory_id=trajectory, render=False))
    sim.reset(options=opts)
    if replay_expert:
        for step in sim.episode.expert_actions:
            if sim.step(to_action(step["api_action"])).truncated:
                break
    out.write_bytes(topdown_png(sim.episode.world))
    typer.echo(f"{out} ({sim.info.scene}, goal {sim.goal_status().goal_condition_fraction:.2f})")
