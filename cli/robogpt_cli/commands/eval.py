"""`robogpt eval episodes`: SR, PLWSR, GC, PLWGC and HLP ACC per ablation (the paper's Table I)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

app = typer.Typer(help="Evaluate the whole agent on ALFRED episodes.", no_args_is_help=True)
console = Console(stderr=True)


@app.callback()
def _group() -> None:
    """Evaluation commands."""


@app.command("episodes")
def episodes(
    paths: Annotated[list[str] | None, typer.Argument(help="traj_data.json files, folders, .tar.zst, .jsonl.zst "
                                                            "or .jsonl episode sets")] = None,
    split: Annotated[str | None, typer.Option(help="a shipped split: valid_seen, unseen_dev, unseen_test "
                                                   "(train floor plans nothing was mined from), train_sample500")] = None,
    workers: Annotated[int, typer.Option(min=1, max=16, help="worker processes")] = 1,
    ablation: Annotated[str, typer.Option(help="comma-separated ablations: full (the paper's: robo planner, "
                                               "Re-Plan, learned perception) or '+'-joined changes to it of "
                                               "gt-perception, no-roboplanner, no-replan, reference-plans (the "
                                               "agent alone), e.g. gt-perception+no-replan")] = "gt-perception",
    annotations: Annotated[str, typer.Option(help="all: every (trajectory, annotation) pair is an episode, as "
                                                  "in ALFRED; first: annotation 0 only")] = "all",
    limit: Annotated[int | None, typer.Option(min=1, help="at most K episodes, trajectories taken a task "
                                                          "type at a time in turn")] = None,
    every: Annotated[int, typer.Option(min=1, help="every N-th trajectory of each task type only")] = 1,
    out: Annotated[Path, typer.Option(help="results folder (results.jsonl, table.md, table.json, table.csv, "
                                           "table.png); a rerun resumes")] = Path("eval-out"),
    with_steps: Annotated[bool, typer.Option("--with-steps", help="plan from the goal and the annotation's "
                                                                  "step-by-step instructions (ALFRED's high + "
                                                                  "low-level setting); use its own --out")] = False,
    max_steps: Annotated[int | None, typer.Option(min=1, max=1000, help="end an episode after N actions "
                                                                       "(default 1000, ALFRED's)")] = None,
    max_failures: Annotated[int | None, typer.Option(min=1, max=10, help="end an episode after N failed "
                                                                    "actions (default 10, ALFRED's)")] = None,
    seed: Annotated[int | None, typer.Option(min=0, max=2**31 - 1, help="the episodes' seed (default 0): "
                                                                    "procedural scenes and the simulator")] = None,
    videos: Annotated[str | None, typer.Option(help="failures or all: also replay those episodes into "
                                                    "videos/<key>__<ablation>.mp4 in --out")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the JSON summary only")] = False,
) -> None:
    """Run the agent on ALFRED episodes per ablation: Table I (SR, PLWSR, GC, PLWGC, HLP ACC).

    Every item runs under every --ablation in process (--workers N processes), with the same
    --max-steps, --max-failures and --seed; rows go to --out/results.jsonl as they finish (the
    progress bar shows the running SR and an ETA), then table.md, .json, .csv and .png. A rerun into
    the same --out resumes; one with other settings is refused. --videos failures|all also writes
    the viewer's video of those episodes into --out/videos/."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from robogpt_cli.evaluation import (
        RunningSR,
        StaleResults,
        UnknownAblation,
        canonical,
        legend,
        load_items,
        perception_pairs,
        run_all,
        run_limits,
        sample,
        setting,
        table,
    )
    from robogpt_cli.video import VIDEO_CHOICES, EvalVideos
    from robogpt_orchestrator.perception_cost import markdown as cost_markdown
    from robogpt_orchestrator.perception_cost import perception_cost
    from robogpt_orchestrator.report import chart_png, csv_text, markdown, read_rows
    from robogpt_shared.redis_server import EmbeddedRedis

    try:
        ablations = list(dict.fromkeys(canonical(a) for a in ablation.split(",") if a.strip()))
    except UnknownAblation as exc:
        raise typer.BadParameter(str(exc)) from exc
    if not paths and not split:
        raise typer.BadParameter("give PATH... or --split")
    if annotations not in ("all", "first"):
        raise typer.BadParameter("--annotations is all or first")
    if videos is not None and videos not in VIDEO_CHOICES:
        raise typer.BadParameter(f"--videos is {' or '.join(VIDEO_CHOICES)}")
    limits = run_limits(max_steps, max_failures, seed)
    items = sample(list(load_items(paths or [], split, with_steps=with_steps, annotations=annotations)),
                   every=every, limit=limit)
    redis = EmbeddedRedis(data_dir=out / "redis", appendonly=False).start()
    sr = RunningSR()
    writer = None
    if videos:
        writer = EvalVideos(out, videos, warn=lambda text: console.print(f"[yellow]{text}[/yellow]"))

    def progress(bar, task, n: int, total: int, row) -> None:
        if row is not None:
            sr.add(row)
        bar.update(task, completed=n, total=total, sr=sr.text())

    try:
        with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.fields[sr]}"), TimeElapsedColumn(), TextColumn("ETA"),
                      TimeRemainingColumn(), console=console) as bar:
            task = bar.add_task(f"{len(items)} episodes x {len(ablations)} ablations", total=None,
                                sr=sr.text())
            run_all(items, ablations, out, workers=workers, redis_url=redis.url, limits=limits, videos=writer,
                    progress=lambda n, total, row: progress(bar, task, n, total, row))
    except StaleResults as exc:
        raise typer.BadParameter(str(exc), param_hint="--out") from exc
    finally:
        redis.stop()
        if writer is not None:
            writer.close()
    if writer is not None:
        console.print(f"videos: {len(writer.written)} written into {writer.folder}"
                      + (f", {len(writer.failed)} could not be made" if writer.failed else ""))
    keys = {i.key for i in items}
    summary = table(out / "results.jsonl", ablations, keys, limits)
    where = setting(split=split, paths=paths or [], with_steps=with_steps, annotations=annotations,
                    ablations=ablations, limits=limits)
    (out / "table.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "setting.json").write_text(json.dumps(where, indent=1) + "\n")
    rows = [r for r in read_rows(out / "results.jsonl") if r["key"] in keys]
    costs = [perception_cost(rows, g, m) for g, m in perception_pairs(ablations)]
    text = "\n\n".join([markdown(summary, where, legend(ablations)), *filter(None, map(cost_markdown, costs))])
    (out / "table.md").write_text(text + "\n")
    (out / "table.csv").write_text(csv_text(summary, where))
    if costs:
        (out / "perception_cost.json").write_text(json.dumps(costs, indent=1) + "\n")
    chart_png(summary, out / "table.png")
    if as_json:
        print(json.dumps({a: {k: m[k] for k in ("sr", "gc", "plwsr", "plwgc", "hlp_acc", "n")}
                          for a, m in summary.items()}))
    else:
        Console().print(text)
        console.print(f"wrote {out}/table.md, table.json, table.csv, table.png"
                      + (", perception_cost.json" if costs else ""))


@app.command("export")
def export(
    results: Annotated[Path, typer.Argument(help="an evaluation's --out folder (its results.jsonl)")],
    out: Annotated[Path, typer.Argument(help="where the JSON goes")],
    fmt: Annotated[str, typer.Option("--format", help="alfred-leaderboard")] = "alfred-leaderboard",
    split: Annotated[str, typer.Option(help="the leaderboard split the episodes go under")] = "tests_seen",
    ablation: Annotated[str, typer.Option(help="whose episodes (an ablation as eval episodes names it)")
                        ] = "gt-perception",
) -> None:
    """Write ALFRED's leaderboard action-sequence JSON ({"tests_seen": [{task_id: [api actions]}], ...})."""
    from robogpt_cli.evaluation import UnknownAblation, canonical
    from robogpt_orchestrator.export import ExportError, write

    try:
        ablation = canonical(ablation)
    except UnknownAblation as exc:
        raise typer.BadParameter(str(exc)) from exc

    if fmt != "alfred-leaderboard":
        raise typer.BadParameter("the only format is alfred-leaderboard")
    path = results / "results.jsonl" if results.is_dir() else results
    if not path.is_file():
        raise typer.BadParameter(f"no results.jsonl at {results}")
    try:
        n = write(path, out, split, ablation)
    except ExportError as exc:
        console.print(f"[red]{exc}[/red]")
        raise typer.Exit(2) from None
    console.print(f"wrote {out}: {n} episodes under {split}")
