"""`robogpt data build`: the planning dataset (JSONL + dataset card)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(help="Datasets the planner trains on.", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """Datasets the planner trains on."""


@app.command("build")
def build(
    alfred: Annotated[Path, typer.Option(help="ALFRED train annotations")] = Path("data/alfred/alfred_train.jsonl.zst"),
    out: Annotated[Path, typer.Option(help="folder for planning.jsonl and report.json")] = Path("data/planning/build"),
    card: Annotated[Path, typer.Option(help="where the dataset card goes")] = Path("data/planning/README.md"),
    seed: Annotated[int, typer.Option(help="random seed (the same seed gives the same file)")] = 0,
    scale: Annotated[float, typer.Option(help="multiply the templated category counts")] = 1.0,
    llm_url: Annotated[str, typer.Option(envvar="ROBOGPT_LLM_URL", help="OpenAI-compatible base URL for self-instruct")] = "",
    llm_model: Annotated[str, typer.Option(envvar="ROBOGPT_LLM_MODEL", help="model name at that endpoint")] = "",
    limit_alfred: Annotated[int, typer.Option(help="only the first N ALFRED records (0 = all)")] = 0,
    self_instruct: Annotated[int, typer.Option(help="how many self-instruct pairs to request (needs --llm-url)")] = 0,
) -> None:
    """Build the planning dataset and its card."""
    from rich.console import Console
    from rich.progress import Progress
    from robogpt_planner.training.dataset.build import DEFAULT_COUNTS
    from robogpt_planner.training.dataset.build import build as run_build
    from robogpt_planner.training.dataset.card import render

    console = Console()
    counts = {k: int(v * scale) for k, v in DEFAULT_COUNTS.items()}
    extra, gen = [], None
    if llm_url and self_instruct > 0:
        from robogpt_planner.training.dataset.self_instruct import SelfInstruct

        gen = SelfInstruct(llm_url, llm_model, seed=seed)
        extra = gen.examples(self_instruct, alfred)
    elif self_instruct > 0:
        console.print("[yellow]no --llm-url: self-instruct skipped; the validator still checks all templated data")
    with Progress(console=console) as progress:
        task = progress.add_task("building", total=None)
        report = run_build(alfred, out, seed=seed, counts=counts, extra=extra, limit_alfred=limit_alfred or None,
                           progress=lambda n: progress.advance(task, n))
    if gen is not None:
        console.print(f"self-instruct: {gen.report()}")
    data = json.loads((out / "report.json").read_text())
    command = f"robogpt data build --seed {seed}" + (f" --scale {scale}" if scale != 1.0 else "")
    card.parent.mkdir(parents=True, exist_ok=True)
    card.write_text(render(data, command))
    console.print(f"{report.total} examples → {out / 'planning.jsonl'}; rejection rate {report.rejection_rate:.2%}; card {card}")
