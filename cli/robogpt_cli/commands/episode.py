"""`robogpt episode video`: a finished episode as a video (MP4 or GIF).

    robogpt episode video 3f2c...e1 -o out.mp4                # a stored episode, from the orchestrator
    robogpt episode video run1/4 --gif -o out.gif             # line 4 of the viewer's evaluation run1
    robogpt episode video 4 --results eval-out -o out.mp4     # line 4 of eval-out/results.jsonl, in process
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

app = typer.Typer(help="Episodes: render one as a video.", no_args_is_help=True)
console = Console(stderr=True)


@app.callback()
def _group() -> None:
    """Episodes: render one as a video."""


def _format(gif: bool, out: Path | None) -> str:
    suffix = out.suffix.lower() if out is not None else ""
    if gif and suffix not in ("", ".gif"):
        raise typer.BadParameter(f"--gif writes a GIF, but {out} ends in {suffix}", param_hint="-o")
    if not gif and suffix not in ("", ".mp4", ".gif"):
        raise typer.BadParameter("the file ends in .mp4 or .gif", param_hint="-o")
    return "gif" if gif or suffix == ".gif" else "mp4"


@app.command("video")
def video(
    episode: Annotated[str, typer.Argument(help="an episode id; NAME/INDEX for line INDEX of the viewer's "
                                                "evaluation NAME; with --results, a line index")],
    out: Annotated[Path | None, typer.Option("-o", "--out", help="the file (default: <episode>.mp4, "
                                                                 "or .gif)")] = None,
    gif: Annotated[bool, typer.Option("--gif", help="an animated GIF (half size) instead of an MP4")] = False,
    fps: Annotated[float, typer.Option(min=0.1, max=30.0, help="steps per second")] = 4.0,
    url: Annotated[str | None, typer.Option(envvar="ORCHESTRATOR_URL", help="the orchestrator (default: the "
                                                                           "local stack's, else "
                                                                           "http://127.0.0.1:8000)")] = None,
    api_token: Annotated[str | None, typer.Option(envvar="ORCHESTRATOR_API_TOKEN",
                                                  help="its API token, when it asks for one")] = None,
    results: Annotated[Path | None, typer.Option(help="an `eval episodes` --out folder (or its results.jsonl): "
                                                      "render its line EPISODE here, with no orchestrator")] = None,
    timeout: Annotated[float, typer.Option(min=1.0, help="seconds to wait for the orchestrator's video")] = 600.0,
) -> None:
    """Render a finished episode: the RGB view with the top-down map beside it (the agent's path), and a
    caption with the step, its action and result and the plan step, one frame per step (frame 0 the
    reset), replayed from its step records as the viewer replays them."""
    from robogpt_cli.video import VideoError, default_url, download, safe_name

    fmt = _format(gif, out)
    path = out or Path(f"{safe_name(episode.replace('/', '-'))}.{fmt}")
    if results is not None:
        _render_local(results, episode, path, fmt, fps)
        return
    import httpx

    headers = {"Authorization": f"Bearer {api_token}"} if api_token else {}
    base = (url or default_url()).rstrip("/")
    try:
        with console.status(f"rendering {episode} on {base} ..."), \
                httpx.Client(base_url=base, headers=headers, timeout=timeout) as client:
            size, diverged = download(client, episode, path, fmt=fmt, fps=fps)
    except VideoError as exc:
        console.print(f"[red]no video:[/] {exc}")
        raise typer.Exit(1) from None
    if diverged is not None:
        console.print(f"[yellow]note:[/] the replay differs from the recording from step {diverged}")
    console.print(f"wrote {path} ({size / 1024:.0f} kB)")


def _render_local(results: Path, episode: str, path: Path, fmt: str, fps: float) -> None:
    from robogpt_cli.video import render_row, wanted
    from robogpt_orchestrator.web.sources import read_line

    file = results / "results.jsonl" if results.is_dir() else results
    if not file.is_file():
        raise typer.BadParameter(f"no results.jsonl at {results}", param_hint="--results")
    if not episode.isdigit():
        raise typer.BadParameter("with --results, EPISODE is a line index (0 is the first line)")
    lines = file.read_text().splitlines()
    row = read_line(lines[int(episode)]) if int(episode) < len(lines) else {}
    if not row or not wanted(row, "all"):
        console.print(f"[red]no video:[/] line {episode} of {file} is not a replayable result "
                      f"({len(lines)} lines; a line that did not run, or from before results carried steps)")
        raise typer.Exit(1)
    with console.status(f"rendering line {episode} of {file} ..."):
        info = render_row(row, file.parent, path, fmt=fmt, fps=fps)
    if info.diverged_at is not None:
        console.print(f"[yellow]note:[/] the replay differs from the recording from step {info.diverged_at}")
    console.print(f"wrote {path} ({info.frames} frames, {path.stat().st_size / 1024:.0f} kB)")
