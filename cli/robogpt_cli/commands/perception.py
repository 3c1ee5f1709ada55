"""Typer commands for the `robogpt` CLI (registered by robogpt_cli.main):

    robogpt train perception [--epochs 10] [--minutes 18] [--out DIR] [--keep-depth DIR]
    robogpt perception eval [--json] [--weights DIR]

The frames are rendered here, with the built-in simulator (robogpt_cli.builders.perception_frames);
perception's training and evaluation code takes them as arrays. Heavy imports (torch, the simulator)
happen inside the commands.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

app = typer.Typer(help="Perception: the learned backend's networks.", no_args_is_help=True)


@app.callback()
def perception() -> None:
    """Perception: the learned backend's networks (a group even with one command)."""


def train_perception(
    out: Path = typer.Option(None, help="weights folder (default: the package's learned/weights)"),
    epochs: int = typer.Option(10, min=1),
    minutes: float = typer.Option(18.0, min=0.1, help="wall-clock budget for training"),
    views: int = typer.Option(3, min=1, help="rendered views per training world"),
    seed: int = typer.Option(0),
    threads: int = typer.Option(1, min=1),
    keep_depth: Path = typer.Option(None, help="train only the segmentation net; take the depth net from this "
                                               "weights folder (e.g. the package's)"),
) -> None:
    """Render frames with the built-in simulator, train both networks, evaluate on held-out plans."""
    from robogpt_perception.learned.evaluate import evaluate
    from robogpt_perception.learned.model import default_weights_dir
    from robogpt_perception.learned.train import TrainConfig, train

    from robogpt_cli.builders.perception_frames import evaluation_frames, training_frames

    out = out or default_weights_dir()
    cfg = TrainConfig(views_per_world=views, epochs=epochs, minutes=minutes, seed=seed, threads=threads)
    card = train(out, lambda: training_frames(cfg), cfg, log=typer.echo, keep_depth=keep_depth)
    result = evaluate(evaluation_frames, out, threads=threads)
    card["eval"] = {k: result[k] for k in ("frames", "floor_plans", "miou", "pixel_accuracy", "depth_abs_rel")}
    (out / "card.json").write_text(json.dumps({**json.loads((out / "card.json").read_text()), "eval": card["eval"]},
                                              indent=2) + "\n")
    typer.echo(json.dumps(card["eval"]))


@app.command("eval")
def eval_command(
    as_json: bool = typer.Option(False, "--json", help="print the full result as JSON"),
    weights: Path = typer.Option(None, help="weights folder (default: the package's)"),
    views: int = typer.Option(2, min=1, help="views per held-out world"),
    max_worlds: int = typer.Option(None, min=1, help="evaluate on the first N held-out worlds only"),
    threads: int = typer.Option(1, min=1),
    rgb_noise: int = typer.Option(0, min=0, max=64, help="add uniform noise of +-N levels to the RGB (a probe)"),
) -> None:
    """mIoU, per-class IoU and depth abs-rel of the learned backend on held-out floor plans."""
    from robogpt_perception.learned.evaluate import evaluate

    from robogpt_cli.builders.perception_frames import evaluation_frames

    result = evaluate(lambda: evaluation_frames(views_per_world=views, max_worlds=max_worlds), weights,
                      threads=threads, rgb_noise=rgb_noise)
    if as_json:
        typer.echo(json.dumps(result, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"held-out floor plans: {result['floor_plans']}, frames: {result['frames']}")
    console.print(f"mIoU {result['miou']:.3f}   pixel accuracy {result['pixel_accuracy']:.3f}   "
                  f"depth abs-rel {result['depth_abs_rel']:.3f}   {result['ms_per_frame']} ms/frame")
    table = Table("class", "IoU")
    for name, iou in result["per_class_iou"].items():
        table.add_row(name, f"{iou:.3f}")
    console.print(table)
