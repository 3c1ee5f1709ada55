"""`robogpt train planner`: supervised fine-tuning of the `robo` planner (or a LoRA adapter)."""

from __future__ import annotations

from pathlib import Path

import typer

app = typer.Typer(help="Train models.", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """Train models."""


@app.command("planner")
def planner(
    data: Path = typer.Option(Path("data/planning/build/planning.jsonl"), help="built dataset (robogpt data build)"),
    cache: Path = typer.Option(Path("data/planning/build/states"), help="MiniLM state cache"),
    out: Path = typer.Option(Path("services/planner/robogpt_planner/weights"), help="where the weights go"),
    work: Path = typer.Option(Path("data/planning/build/train"), help="checkpoints (resumable)"),
    seed: int = typer.Option(0),
    epochs: int = typer.Option(5),
    batch_size: int = typer.Option(64),
    lr: float = typer.Option(1e-3),
    threads: int = typer.Option(1, help="torch threads (1 is fastest on a shared 2-core box)"),
    max_steps: int = typer.Option(0, help="stop after this many steps (0 = all epochs)"),
    resume: bool = typer.Option(True, help="continue from the checkpoint in --work"),
    lora: bool = typer.Option(False, help="LoRA fine-tuning of an HF causal LM instead (plan as text)"),
    hf_model: str = typer.Option("", help="with --lora: a local HF causal LM folder"),
) -> None:
    """Train the planner; the same seed, data and thread count rebuild the same weights."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    console = Console()
    if not data.exists():
        raise typer.BadParameter(f"{data} does not exist: run `robogpt data build` first", param_hint="--data")
    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
               TextColumn("loss {task.fields[loss]:.4f}"), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console) as progress:
        task = progress.add_task("training", total=None, loss=float("nan"))

        def tick(step: int, total: int, loss: float) -> None:
            progress.update(task, completed=step, total=total, loss=loss)

        if lora:
            from robogpt_planner.model.lora import LoraConfig, train_lora

            if not hf_model:
                raise typer.BadParameter("--lora needs --hf-model", param_hint="--hf-model")
            result = train_lora(data, hf_model, out, LoraConfig(seed=seed, epochs=epochs, lr=lr,
                                max_steps=max_steps or None, threads=threads), progress=tick)
            console.print(f"LoRA adapter: {result}")
            return
        from robogpt_planner.model.train import TrainConfig, train

        cfg = TrainConfig(seed=seed, epochs=epochs, batch_size=batch_size, lr=lr, threads=threads,
                          max_steps=max_steps or None)
        result = train(data, cache, out, work, cfg=cfg, resume=resume, log=console.print, progress=tick)
    console.print(f"{result.steps} steps in {result.seconds:.0f} s, loss {result.final_loss:.4f}; weights in {out}")
