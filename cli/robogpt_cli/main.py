"""The `robogpt` command: the one entry point for everything users run."""

from __future__ import annotations

from typing import Annotated

import typer

from robogpt_cli.commands import data, demo, episode, perception, plan, replan, sim, stack, train, worker
from robogpt_cli.commands import eval as evaluation

app = typer.Typer(no_args_is_help=True, add_completion=False, help="RoboGPT: plan, act, re-plan — on a CPU.")
PACKAGES = ("robogpt-cli", "robogpt-shared", "robogpt-orchestrator", "robogpt-planner", "robogpt-perception",
            "robogpt-replan", "robogpt-simulator")


def versions() -> dict[str, str | None]:
    """The installed version of each RoboGPT distribution (None: not installed)."""
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def _print_version(value: bool) -> None:
    if not value:
        return
    found = versions()
    typer.echo(f"robogpt {found['robogpt-cli'] or 'not installed'}")
    for name, v in found.items():
        if name != "robogpt-cli":
            typer.echo(f"  {name} {v or 'not installed'}")
    raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                          help="print the installed versions and exit")] = False,
) -> None:
    """RoboGPT: plan, act, re-plan — on a CPU."""


app.command()(stack.up)
app.command()(stack.down)
app.command()(stack.status)
app.command()(demo.demo)
app.add_typer(worker.app, name="worker")
app.add_typer(evaluation.app, name="eval")
app.add_typer(episode.app, name="episode")
app.add_typer(plan.app, name="plan")
app.add_typer(replan.app, name="replan")
app.add_typer(sim.app, name="sim")
app.add_typer(perception.app, name="perception")
app.add_typer(data.app, name="data")
train.app.command("perception")(perception.train_perception)
app.add_typer(train.app, name="train")

if __name__ == "__main__":
    app()
