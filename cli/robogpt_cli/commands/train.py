"""`robogpt train planner`: supervised fine-tuning of the `robo` planner (or a LoRA adapter)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(help="Train models.", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """Train models."""


@app.command("planner")
def planner(
    data: Annotated[Path, typer.Option(help="built dataset (robogpt data build)")] = Path(
        "data/planning/build/planning.jsonl"),
    cache: Annotated[Path, typer.Option(help="MiniLM state cache")] = Path("data/planning/build/states"),
    out: Annotated[Path, typer.Option(help="where the weights go")] = Path(
        "services/planner/robogpt_planner/weights"),
    work: Annotated[Path, typer.Option(help="checkpoints (resumable)")] = Path("data/planning/build/train"),
    seed: Annotated[int, typer.Option()] = 0,
    epochs: Annotated[int, typer.Option()] = 4,
    batch_size: Annotated[int, typer.Option()] = 64,
    lr: Annotated[float, typer.Option()] = 2e-3,
    threads: Annotated[int, typer.Option(help="torch threads (1 is fastest on a shared 2-core box)")] = 1,
    max_steps: Annotated[int, typer.Option(help="stop after this many steps (0 = all epochs)")] = 0,
    resume: Annotated[bool, typer.Option(help="continue from the checkpoint in --work")] = True,
    lora: Annotated[bool, typer.Option(help="LoRA-tune an HF causal LM instead (plan as text)")] = False,
    hf_model: Annotated[str, typer.Option(help="with --lora: a local HF causal LM folder")] = "",
    readers: Annotated[bool, typer.Option(help="also fine-tune the goal + steps slot reader (2 MiniLM layers; no measured gain)")] = False,
    goal_reader: Annotated[bool, typer.Option(help="also fine-tune a goal-only reader (6 layers; no measured gain)")] = False,
    reader_epochs: Annotated[int, typer.Option(help="epochs of the goal-only reader")] = 3,
    reader_steps_epochs: Annotated[int, typer.Option(help="epochs of the goal + steps reader")] = 1,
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
            if not console.is_terminal and (step % 100 == 0 or step == total):  # logs: a line per 100 steps
                console.print(f"step {step}/{total} loss {loss:.4f}")

        if lora:
            from robogpt_planner.training.lora import LoraConfig, train_lora

            if not hf_model:
                raise typer.BadParameter("--lora needs --hf-model", param_hint="--hf-model")
            result = train_lora(data, hf_model, out, LoraConfig(seed=seed, epochs=epochs, lr=lr,
                                max_steps=max_steps or None, threads=threads), progress=tick)
            console.print(f"LoRA adapter: {result}")
            return
        from robogpt_planner.training.train import TrainConfig, train

        cfg = TrainConfig(seed=seed, epochs=epochs, batch_size=batch_size, lr=lr, threads=threads,
                          max_steps=max_steps or None)
        result = train(data, cache, out, work, cfg=cfg, resume=resume, log=console.print, progress=tick)
        console.print(f"{result.steps} steps in {result.seconds:.0f} s, loss {result.final_loss:.4f}; weights in {out}")
        from robogpt_planner.training.train_reader import ReaderTrainConfig, train_readers

        kinds = (("goal",) if goal_reader else ()) + (("steps",) if readers else ())
        if kinds:
            progress.update(task, description="slot readers", completed=0, total=None)
        rcfg = ReaderTrainConfig(seed=seed, threads=threads, max_steps=max_steps or None)
        # the fusion weights (readers.json) are written in any case: the template prior needs no training
        infos = train_readers(data, out, work, kinds=kinds, cfg=rcfg,
                              epochs={"goal": reader_epochs, "steps": reader_steps_epochs},
                              resume=resume, log=console.print, progress=tick)
        for kind, info in infos.items():
            console.print(f"{kind} reader: {info['steps']} steps in {info['train_seconds_this_run']:.0f} s")
