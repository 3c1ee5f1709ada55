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
    out: Annotated[Path | None, typer.Option(
        help="where the weights go: for robo the package's weights/ by default; for --lora required, a folder "
             "of your own (adapter + checkpoints/)")] = None,
    work: Annotated[Path, typer.Option(help="robo checkpoints (resumable)")] = Path("data/planning/build/train"),
    seed: Annotated[int, typer.Option()] = 0,
    epochs: Annotated[int | None, typer.Option(help="epochs (default 4; --lora: 1)")] = None,
    batch_size: Annotated[int | None, typer.Option(help="examples per step (default 64; --lora: 8 per device)")] = None,
    lr: Annotated[float | None, typer.Option(help="peak learning rate (default 2e-3; --lora: 2e-4)")] = None,
    threads: Annotated[int, typer.Option(help="torch threads on CPU (1 is fastest on a shared 2-core box)")] = 1,
    max_steps: Annotated[int, typer.Option(help="stop after this many (optimizer) steps (0 = all epochs)")] = 0,
    resume: Annotated[bool, typer.Option(
        help="continue from the last checkpoint (in --work; --lora: in OUT/checkpoints)")] = True,
    lora: Annotated[bool, typer.Option(help="LoRA-tune an HF causal LM instead (plan as text; the hf backend)")] = False,
    hf_model: Annotated[str, typer.Option(help="with --lora: a local HF causal LM folder")] = "",
    grad_accum: Annotated[int | None, typer.Option(help="--lora: micro-batches per optimizer step (default 4)")] = None,
    schedule: Annotated[str | None, typer.Option(
        help="--lora: cosine (default), linear or constant after warm-up")] = None,
    warmup: Annotated[float | None, typer.Option(help="--lora: share of the steps warming up (default 0.03)")] = None,
    device: Annotated[str | None, typer.Option(help="--lora: auto (default: cuda when there is a GPU), cpu or cuda")] = None,
    dtype: Annotated[str | None, typer.Option(
        help="--lora: auto (default: bfloat16 on a GPU that has it, float32 on CPU), float32, bfloat16 or float16")] = None,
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

        lora_only = {"grad_accum": grad_accum, "schedule": schedule, "warmup": warmup, "device": device,
                     "dtype": dtype}
        if lora:
            _train_lora(data, out, hf_model, resume=resume, progress=tick, log=console.print,
                        options=lora_only | {"seed": seed, "epochs": epochs, "batch_size": batch_size, "lr": lr,
                                             "threads": threads, "max_steps": max_steps or None})
            return
        if given := ["--" + name.replace("_", "-") for name, value in lora_only.items() if value is not None]:
            raise typer.BadParameter(f"{', '.join(given)}: only with --lora", param_hint=given[0])
        out = Path("services/planner/robogpt_planner/weights") if out is None else out
        epochs = 4 if epochs is None else epochs
        batch_size = 64 if batch_size is None else batch_size
        lr = 2e-3 if lr is None else lr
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



def _train_lora(data: Path, out: Path | None, hf_model: str, *, resume: bool, options: dict, progress, log) -> None:
    """`options`: LoraConfig fields, None where the user gave none (LoraConfig's default then)."""
    from robogpt_planner.training.lora import LoraConfig, check_out_dir, train_lora

    if not hf_model:
        raise typer.BadParameter("--lora needs --hf-model", param_hint="--hf-model")
    if out is None:
        raise typer.BadParameter("--lora needs --out, a folder of your own for the adapter", param_hint="--out")
    try:
        check_out_dir(out)
        cfg = LoraConfig(**{k: v for k, v in options.items() if v is not None or k == "max_steps"})
        result = train_lora(data, hf_model, out, cfg, progress=progress, resume=resume)
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from exc
    log(f"LoRA adapter in {out}: {result['steps']} steps (resumed from {result['resumed_from']}), "
        f"loss {result['final_loss']:.4f}, {result['examples']} examples ({result['too_long']} too long); "
        f"serve it with PLANNER_HF_MODEL_PATH={hf_model} PLANNER_HF_ADAPTER_PATH={out}")
