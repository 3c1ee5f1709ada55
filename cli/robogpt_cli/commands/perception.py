"""Typer commands for the `robogpt` CLI (registered by robogpt_cli.main):

    robogpt train perception [--appearance textured] [--minutes 35] [--out DIR] [--resume]
    robogpt perception eval [--appearance textured] [--json] [--weights DIR]

The frames are rendered here, with the built-in simulator (robogpt_cli.builders.perception_frames):
training frames from training floor plans with training appearance seeds, the confirm threshold
calibrated on unseen_dev floor plans with validation seeds, figures on unseen_test floor plans with
evaluation seeds. Perception's training and evaluation code takes them as arrays. Heavy imports
(torch, the simulator) happen inside the commands.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import typer

app = typer.Typer(help="Perception: the learned backend's network.", no_args_is_help=True)

Appearance = Literal["flat", "textured"]
CHECKPOINT = Path.home() / ".cache/robogpt/perception-train.pt"
CARD_EVAL_KEYS = ("frames", "floor_plans", "appearance_seeds", "miou", "pixel_accuracy", "instance_ap50",
                  "depth_abs_rel", "depth_delta_1_25", "confirm")


@app.callback()
def perception() -> None:
    """Perception: the learned backend's network (a group even with one command)."""


def train_perception(
    out: Path = typer.Option(None, help="weights folder (default: the package's learned/weights)"),
    appearance: Appearance = typer.Option("textured", help="how the frames look: flat colours or textured"),
    flat_every: int = typer.Option(6, min=0, help="textured: render every Nth training world flat (0: none)"),
    epochs: int = typer.Option(8, min=1),
    minutes: float = typer.Option(35.0, min=0.1, help="wall-clock budget for rendering and training"),
    views: int = typer.Option(3, min=1, help="rendered views per training world"),
    max_worlds: int = typer.Option(None, min=1, help="train on the first N training worlds only"),
    seed: int = typer.Option(0),
    threads: int = typer.Option(2, min=1),
    checkpoint: Path = typer.Option(CHECKPOINT, help="training state, written as it goes (for --resume)"),
    resume: bool = typer.Option(False, help="continue from --checkpoint"),
    eval_views: int = typer.Option(2, min=1, help="views per validation / evaluation world"),
    eval_worlds_per_plan: int = typer.Option(5, min=1, help="validation / evaluation worlds per floor plan"),
) -> None:
    """Render frames with the built-in simulator, train the network, calibrate the confirm threshold on
    validation frames (unseen_dev), evaluate on unseen_test."""
    from robogpt_perception.learned.evaluate import calibrate_confirm, evaluate
    from robogpt_perception.learned.model import default_weights_dir
    from robogpt_perception.learned.train import TrainConfig, train

    from robogpt_cli.builders.perception_frames import evaluation_frames, training_frames, validation_frames

    out = out or default_weights_dir()
    cfg = TrainConfig(appearance=appearance, flat_every=flat_every if appearance == "textured" else 0,
                      views_per_world=views, max_worlds=max_worlds, epochs=epochs, minutes=minutes, seed=seed,
                      threads=threads)
    sets = {"appearance": appearance, "views_per_world": eval_views, "worlds_per_plan": eval_worlds_per_plan}
    valid = lambda: validation_frames(**sets)
    card = train(out, lambda: training_frames(cfg), cfg, log=typer.echo, checkpoint=checkpoint, resume=resume,
                 calibrate=lambda net: calibrate_confirm(net, net, valid, threads))
    result = evaluate(lambda: evaluation_frames(**sets), out, threads=threads)
    card["eval"] = {k: result[k] for k in CARD_EVAL_KEYS if k in result}
    (out / "card.json").write_text(json.dumps({**json.loads((out / "card.json").read_text()), "eval": card["eval"]},
                                              indent=2) + "\n")
    typer.echo(json.dumps(card["eval"]))


@app.command("eval")
def eval_command(
    as_json: bool = typer.Option(False, "--json", help="print the full result as JSON"),
    weights: Path = typer.Option(None, help="weights folder (default: the package's)"),
    appearance: Appearance = typer.Option("textured", help="how the frames look: flat colours or textured "
                                                            "(evaluation appearance seeds)"),
    views: int = typer.Option(2, min=1, help="views per world"),
    worlds_per_plan: int = typer.Option(5, min=1, help="worlds of each unseen_test floor plan"),
    max_worlds: int = typer.Option(None, min=1, help="evaluate on the first N worlds only"),
    threads: int = typer.Option(1, min=1),
    rgb_noise: int = typer.Option(0, min=0, max=64, help="add uniform noise of +-N levels to the RGB (a probe)"),
) -> None:
    """mIoU, per-type IoU, instance AP@0.5, depth abs-rel and δ<1.25 of the learned backend on unseen_test
    floor plans (evaluation appearance seeds)."""
    from robogpt_perception.learned.evaluate import evaluate

    from robogpt_cli.builders.perception_frames import evaluation_frames

    result = evaluate(lambda: evaluation_frames(appearance=appearance, views_per_world=views,
                                                worlds_per_plan=worlds_per_plan, max_worlds=max_worlds),
                      weights, threads=threads, rgb_noise=rgb_noise)
    if as_json:
        typer.echo(json.dumps(result, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(f"unseen_test floor plans {', '.join(result['floor_plans'])}; {result['frames']} frames, "
                  f"300 x 300, appearance {appearance}")
    console.print("appearance seeds: " + "; ".join(
        f"{plan}: {', '.join('flat' if s is None else str(s) for s in seeds)}"
        for plan, seeds in result["appearance_seeds"].items()))
    console.print(f"mIoU {result['miou']:.3f} ({result['classes_present']} types present)   "
                  f"pixel accuracy {result['pixel_accuracy']:.3f}   "
                  f"instance AP@0.5 {result.get('instance_ap50', float('nan')):.3f} "
                  f"({result.get('gt_instances', 0)} instances)")
    console.print(f"depth abs-rel {result['depth_abs_rel']:.3f}   δ<1.25 {result['depth_delta_1_25']:.3f}   "
                  f"{result['ms_per_frame']} ms/frame")
    if "confirm" in result:
        c = result["confirm"]
        console.print(f"confirmed inventory at {c['confirm_pixels']} px (calibrated on {', '.join(c['calibrated_on'])}): "
                      f"precision {c['precision']:.3f}  recall {c['recall']:.3f}")
    table = Table("type", "IoU", "AP@0.5")
    ap = result.get("per_class_ap50", {})
    for name, iou in result["per_class_iou"].items():
        table.add_row(name, f"{iou:.3f}", f"{ap[name]:.3f}" if name in ap else "-")
    console.print(table)
