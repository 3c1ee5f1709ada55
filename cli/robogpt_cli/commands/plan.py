"""`robogpt plan ...`: HLP ACC of a planner backend on a JSONL file, in process (no server needed).

    robogpt plan eval data/alfred/alfred_valid_seen.jsonl.zst [--backend template] [--with-steps] [--json]
    robogpt plan eval data/planner/generalization_dev.jsonl --backend template
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(no_args_is_help=True, add_completion=False, help="RoboPlanner: evaluate plans (HLP ACC).")
console = Console()
progress_console = Console(stderr=True)  # the bar goes to stderr: stdout keeps the table or the JSON

EvalFile = Annotated[Path, typer.Argument(exists=True, dir_okay=False, readable=True,
                                          help="JSONL (or .jsonl.zst): instruction + plan or ALFRED task fields.")]


@app.callback()
def _group() -> None:
    """RoboPlanner: evaluate plans (HLP ACC)."""


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _share(x: float | None) -> str:
    """A percentage, or "n/a" where nothing was counted (precision with no plan returned)."""
    return "n/a" if x is None else _pct(x)


@contextmanager
def eval_progress(description: str, total: int, bar_console: Console) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar on `bar_console` (stderr) while `total` items are evaluated; it yields the
    `progress(done, total)` callback the evaluation calls. Only on a terminal: piped or captured
    output (scripts, CI, `--json > file` with stderr redirected too) gets no bar."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=bar_console,
                  disable=not bar_console.is_terminal) as bar:
        task = bar.add_task(description, total=total)
        yield lambda done, of: bar.update(task, completed=done, total=of)


@app.command("eval")
def eval_(
    file: EvalFile,
    backend: Annotated[str | None, typer.Option(help="robo, template, hf, openai (default: the service's)")] = None,
    with_steps: Annotated[bool, typer.Option("--with-steps", help="pass each record's low_level as steps")] = False,
    limit: Annotated[int | None, typer.Option(min=1, help="only the first N records")] = None,
    perturb: Annotated[str | None, typer.Option(help="rewrite each instruction: lower, typos, polite")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Print HLP ACC overall and per task type / category, precision (exactly right / returned plans)
    and refusal rate (4xx) beside it, step accuracy, confusion and latency."""
    from robogpt_planner.main import build_service
    from robogpt_planner.registry import BACKENDS
    from robogpt_planner.settings import PlannerSettings
    from robogpt_planner.training.evaluate import (
        PERTURBATIONS,
        evaluate,
        load_records,
    )
    from robogpt_shared.kit.errors import ServiceError
    from robogpt_shared.plan import PlanError

    if perturb is not None and perturb not in PERTURBATIONS:
        raise typer.BadParameter(f"one of {', '.join(PERTURBATIONS)}", param_hint="--perturb")

    if backend is not None and backend not in BACKENDS:
        raise typer.BadParameter(f"unknown backend {backend!r}; known: {', '.join(sorted(BACKENDS.names()))}",
                                 param_hint="--backend")
    try:
        records = load_records(file, limit)
    except (ValueError, UnicodeDecodeError) as exc:
        raise typer.BadParameter(f"not JSONL: {exc}", param_hint="FILE") from exc

    async def run():
        # only the backend asked for is built and warmed (PLANNER_* settings still apply to it)
        settings = PlannerSettings(backends=[backend], default_backend=backend) if backend else PlannerSettings()
        service = build_service(settings)
        await service.warmup()
        with eval_progress(f"planning {len(records)} instructions", len(records), progress_console) as progress:
            return await evaluate(service, records, backend=backend, with_steps=with_steps, perturbation=perturb,
                                  progress=progress)

    try:
        result = asyncio.run(run())
    except ServiceError as exc:
        console.print(f"[red]{exc.code}[/red]: {exc.message}")
        raise typer.Exit(2) from exc
    except (PlanError, KeyError) as exc:
        raise typer.BadParameter(f"a record has no usable reference plan: {exc}", param_hint="FILE") from exc
    out = result.as_dict()
    out["perturbation"] = perturb
    if as_json:
        typer.echo(json.dumps(out))
        return
    _print(out, file, with_steps)


def _print(out: dict, file: Path, with_steps: bool) -> None:
    mode = ("goal + steps" if with_steps else "goal only") + (f", perturbed: {out['perturbation']}"
                                                                 if out.get("perturbation") else "")
    console.print(f"[bold]{file.name}[/bold]  backend={out['backend']}  model={out['model']}  ({mode})")
    console.print(
        f"HLP ACC [bold]{_pct(out['hlp_acc'])}[/bold] ({out['correct']}/{out['n']})   "
        f"precision [bold]{_share(out['precision'])}[/bold] ({out['correct']}/{out['returned']} returned)   "
        f"refused {_pct(out['refusal_rate'])} ({out['refused']})   "
        f"step accuracy {_pct(out['step_acc'])}"
    )
    table = Table("task type / category", "n", "HLP ACC", "precision", "refused", "step acc")
    for name, s in out["per_type"].items():
        table.add_row(name, str(s["n"]), _pct(s["hlp_acc"]),
                      f"{_share(s['precision'])} ({s['correct']}/{s['returned']})",
                      f"{_pct(s['refusal_rate'])} ({s['refused']})", _pct(s["step_acc"]))
    console.print(table)
    confusion = Table("reference", "predicted plan shape", "n", title="task-type confusion (off-diagonal)")
    for c in out["confusion"]:
        if c["reference"] != c["predicted"]:
            confusion.add_row(c["reference"], c["predicted"], str(c["n"]))
    console.print(confusion)
    lat = out["latency_ms"]
    console.print(f"latency per instruction: p50 {lat['p50']:.2f} ms, p90 {lat['p90']:.2f} ms, "
                  f"p99 {lat['p99']:.2f} ms, mean {lat['mean']:.2f} ms")
    if out["errors"]:
        console.print(f"errors: {out['errors']}")


@app.command("match")
def match(
    file: EvalFile,
    embeddings: Annotated[bool, typer.Option(help="MiniLM fallback for words the lexicon lacks")] = True,
    min_similarity: Annotated[float, typer.Option(min=0.0, max=1.0)] = 0.55,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Measure the Match stage alone: labelled subgoals ({subgoals, steps} per record) → canonical steps."""
    from robogpt_planner.match import Matcher
    from robogpt_planner.training.evaluate import evaluate_match, load_records

    embed = None
    if embeddings:
        from robogpt_planner.embed import TypeEmbedder

        embed = TypeEmbedder()
    try:
        report = evaluate_match(Matcher(embed, min_similarity), load_records(file))
    except (KeyError, ValueError) as exc:
        raise typer.BadParameter(f"records need 'subgoals' and 'steps': {exc}", param_hint="FILE") from exc
    report["embeddings"] = embeddings
    if as_json:
        typer.echo(json.dumps(report))
        return
    console.print(f"[bold]{file.name}[/bold]  {report['subgoals']} subgoals in {report['records']} records"
                  f"  (embeddings {'on' if embeddings else 'off'})")
    console.print(f"exact steps {_pct(report['exact'])}   first action {_pct(report['first_action_acc'])}   "
                  f"first object {_pct(report['first_object_acc'])}   unmatched {report['unmatched']}   "
                  f"records all exact {_pct(report['records_all_exact'])}")


@app.command("run")
def run_(
    instruction: Annotated[str, typer.Argument(help="what the robot should do")],
    prefix: Annotated[str | None, typer.Option(help="environment context, e.g. 'There is no microwave.'")] = None,
    step: Annotated[list[str] | None, typer.Option("--step", help="a step-by-step instruction (repeat)")] = None,
    backend: Annotated[str | None, typer.Option(help="robo, template, hf, openai")] = None,
    url: Annotated[str | None, typer.Option(help="ask a running planner (e.g. http://127.0.0.1:8001)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the PlanResponse JSON")] = False,
) -> None:
    """Plan one instruction and print the subgoals and the canonical plan."""
    from pydantic import ValidationError
    from robogpt_shared.contracts.planner import PlanRequest
    from robogpt_shared.kit.errors import ServiceError

    try:
        request = PlanRequest(instruction=instruction, prefix=prefix, steps=step or None, backend=backend)
    except ValidationError as exc:
        raise typer.BadParameter("; ".join(e["msg"] for e in exc.errors()), param_hint="INSTRUCTION") from exc

    async def ask():
        if url:
            from robogpt_shared.clients.planner import PlannerClient

            async with PlannerClient(url, timeout=120) as client:
                return await client.plan(request)
        from robogpt_planner.main import build_service
        from robogpt_planner.settings import PlannerSettings

        settings = PlannerSettings(backends=[backend], default_backend=backend) if backend else PlannerSettings()
        service = build_service(settings)
        await service.warmup()
        return await service.plan(request)

    try:
        response = asyncio.run(ask())
    except (ServiceError, ValueError) as exc:
        console.print(f"[red]{getattr(exc, 'code', 'error')}[/red]: {getattr(exc, 'message', exc)}")
        raise typer.Exit(1) from exc
    if as_json:
        typer.echo(response.model_dump_json())
        return
    console.print(f"backend={response.backend} model={response.model} ({response.latency_ms:.1f} ms)")
    for i, (s, sub) in enumerate(zip(response.plan, response.subgoals + [""] * len(response.plan)), 1):
        console.print(f"{i:2d}. {s.text:<28} [dim]{sub}[/dim]")
