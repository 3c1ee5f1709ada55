"""The `robogpt` command: the one entry point for everything users run."""

from __future__ import annotations

import typer

from robogpt_cli.commands import data, demo, perception, plan, replan, sim, stack, train, worker
from robogpt_cli.commands import eval as evaluation

app = typer.Typer(no_args_is_help=True, add_completion=False, help="RoboGPT: plan, act, re-plan — on a CPU.")
app.command()(stack.up)
app.command()(stack.down)
app.command()(stack.status)
app.command()(demo.demo)
app.add_typer(worker.app, name="worker")
app.add_typer(evaluation.app, name="eval")
app.add_typer(plan.app, name="plan")
app.add_typer(replan.app, name="replan")
app.add_typer(sim.app, name="sim")
app.add_typer(perception.app, name="perception")
app.add_typer(data.app, name="data")
train.app.command("perception")(perception.train_perception)
app.add_typer(train.app, name="train")

if __name__ == "__main__":
    app()
