"""`robogpt replan ...`: score the Re-Plan service on JSONL cases, in process (no server needed).

    robogpt replan eval data/replan/replan_dev.jsonl [--json] [--threshold 0.85] [--strategy llm]
    robogpt replan sweep data/replan/replan_dev.jsonl [--representation lexicon|raw|split] [--json]
"""

from __future__ import annotations

import asyncio
import json
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from robogpt_cli.commands.plan import eval_progress

app = typer.Typer(no_args_is_help=True, add_completion=False, help="Re-Plan: evaluate target substitution.")
console = Console()
progress_console = Console(stderr=True)  # the bar goes to stderr: stdout keeps the table or the JSON

CasesFile = Annotated[Path, typer.Argument(exists=True, dir_okay=False, readable=True,
                                           help="JSONL cases {target, inventory, expected, acceptable}.")]


class Representation(StrEnum):
    LEXICON = "lexicon"  # the service's representation: names, aliases, kind, is_a per type
    RAW = "raw"  # bare CamelCase names, as the paper's rule would see them
    SPLIT = "split"  # names split into lower-case words


def _service(threshold: float | None, llm_base_url: str | None, llm_model: str | None):
    from robogpt_replan.main import build_service  # loads torch: only when a command runs
    from robogpt_replan.settings import ReplanSettings

    overrides: dict[str, object] = {}
    if threshold is not None:
        overrides["threshold"] = threshold
    if llm_base_url:
        overrides["llm_base_url"] = llm_base_url
    if llm_model:
        overrides["llm_model"] = llm_model
    service = build_service(ReplanSettings(**overrides))
    asyncio.run(service.warmup())
    return service


def _cases(path: Path):
    from robogpt_replan.evaluate import CaseFileError, load_cases

    try:
        return load_cases(path)
    except (CaseFileError, UnicodeDecodeError) as exc:
        raise typer.BadParameter(str(exc), param_hint="FILE") from exc


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


@app.command("eval")
def eval_(
    file: CasesFile,
    as_json: Annotated[bool, typer.Option("--json", help="Print only {accuracy, n, precision, abstain_recall}.")] = False,
    threshold: Annotated[float | None, typer.Option(min=0.0, max=1.0, help="Default: REPLAN_THRESHOLD.")] = None,
    strategy: Annotated[str, typer.Option(help="embedding | llm")] = "embedding",
    llm_base_url: Annotated[str | None, typer.Option(help="OpenAI-compatible base URL (llm strategy).")] = None,
    llm_model: Annotated[str | None, typer.Option(help="Model name for the llm strategy.")] = None,
) -> None:
    """Accuracy (right substitution or right abstention), substitution precision, abstention recall."""
    from robogpt_shared.contracts.replan import ReplanStrategy
    from robogpt_shared.kit.errors import ServiceError
    from robogpt_replan.evaluate import predict, score

    try:
        chosen = ReplanStrategy(strategy)
    except ValueError as exc:
        raise typer.BadParameter("embedding or llm", param_hint="--strategy") from exc
    cases = _cases(file)
    service = _service(threshold, llm_base_url, llm_model)
    try:
        with eval_progress(f"re-planning {len(cases)} cases", len(cases), progress_console) as progress:
            preds = asyncio.run(predict(service, cases, strategy=chosen, progress=progress))
    except ServiceError as exc:
        console.print(f"[red]{exc.code}[/]: {exc.message}")
        raise typer.Exit(1) from exc
    finally:
        asyncio.run(service.aclose())
    result = score(cases, [p for p, _ in preds])
    if as_json:
        typer.echo(json.dumps(result.as_json()))
        return
    table = Table(title=f"Re-Plan on {file.name} ({chosen}, threshold {service.threshold})")
    for col in ("n", "accuracy", "precision", "abstain recall", "substitutions"):
        table.add_column(col, justify="right")
    table.add_row(str(result.n), _pct(result.accuracy), _pct(result.precision), _pct(result.abstain_recall),
                  str(result.substitutions))
    console.print(table)
    for case, (pred, sim) in zip(cases, preds, strict=True):
        if not case.right(pred):
            console.print(f"  wrong: {case.id or ''} {case.target!r} -> {pred} ({sim:.3f}); expected {case.expected}")


@app.command()
def sweep(
    file: CasesFile,
    representation: Annotated[Representation, typer.Option(help="How targets and candidates are embedded.")] = (
        Representation.LEXICON),
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
) -> None:
    """Accuracy / precision / abstention recall at thresholds 0.50 ... 1.00 (each case ranked once)."""
    from robogpt_replan.evaluate import raw_name_ranker
    from robogpt_replan.evaluate import sweep as run_sweep

    cases = _cases(file)
    service = _service(None, None, None)
    ranker = None
    if representation is not Representation.LEXICON:
        ranker = raw_name_ranker(service.matcher.embedder, split=representation is Representation.SPLIT)
    rows = run_sweep(service, cases, [round(0.5 + 0.05 * i, 2) for i in range(11)], ranker)
    if as_json:
        typer.echo(json.dumps([{"threshold": t, **s.as_json()} for t, s in rows]))
        return
    table = Table(title=f"{file.name}, {representation} representation")
    for col in ("threshold", "accuracy", "precision", "abstain recall", "substitutions"):
        table.add_column(col, justify="right")
    for t, s in rows:
        table.add_row(f"{t:.2f}", _pct(s.accuracy), _pct(s.precision), _pct(s.abstain_recall), str(s.substitutions))
    console.print(table)


@app.command()
def calibrate(
    file: CasesFile,
    folds: Annotated[int, typer.Option(min=2, max=20, help="cross-validation folds")] = 5,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Cross-validated threshold: each fold scored at the threshold picked on the others (the held-out
    figure, not the fit), per kind of case, and the threshold picked on all of them."""
    from robogpt_replan.evaluate import cross_validate

    result = cross_validate(_service(None, None, None), _cases(file), folds)
    if as_json:
        typer.echo(json.dumps(result))
        return
    h = result["held_out"]
    console.print(f"{file.name}, {folds}-fold: held-out accuracy {_pct(h['accuracy'])}, precision "
                  f"{_pct(h['precision'])}, abstain recall {_pct(h['abstain_recall'])} (n {h['n']}); fold thresholds "
                  f"{result['fold_thresholds']}; threshold on all: {result['threshold']:.2f}")
    for kind, acc in result["by_kind"].items():
        console.print(f"  {kind}: {_pct(acc)}")


if __name__ == "__main__":
    app()
