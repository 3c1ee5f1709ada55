"""Train the `learned` backend's network (model.PerceptionUNet) on the frames given
(`robogpt train perception` renders them with the built-in simulator: the CLI's
builders/perception_frames.py), then calibrate the confirmed-inventory threshold on validation frames.

Each step: a batch of `batch` frames (150 x 150), each cut to its own `crop` x `crop` window (with
probability `focus` centred, give or take a quarter crop, on a random object pixel, else uniform:
`crop_origin`) and flipped left-right half the time; loss = class-balanced cross-entropy (`balanced_weights`) + L1 on
log-depth, Adam. The learning rate warms up over the first 5% and then follows a cosine to zero over
the run's progress, progress being the larger of steps done / steps planned and time spent / `minutes`,
so a run cut short by its time budget still ends annealed. CPU, `threads` threads.

Seeded: the initial weights by `seed`, the batches and crops of step s by (seed, s), so two runs on the
same frames see the same data in the same order (the learning rate is the same too when the step
count, not the time budget, ends the run). Resumable: every `checkpoint_every` steps, and at the end,
the weights, the optimiser's state, the step and the time spent go to `checkpoint`; `resume=True`
continues from there. The result is written as safetensors + card.json (see model.py).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from robogpt_perception.learned.data import FrameSource, resolve
from robogpt_perception.learned.model import (
    MIN_DEPTH,
    PerceptionUNet,
    classes,
    log_depth_of,
    net_input,
    normalise,
    ray_prior,
    save,
)


@dataclass(frozen=True)
class TrainConfig:
    # how the caller builds the training frames (recorded in the weights card; train() takes the frames)
    appearance: str = "textured"
    flat_every: int = 6  # every 6th training world flat, so the net also serves the flat default
    views_per_world: int = 3
    max_worlds: int | None = None
    # the optimisation
    epochs: int = 8
    minutes: float = 35.0
    batch: int = 8
    crop: int = 80
    lr: float = 2e-3
    focus: float = 0.7  # share of crops centred on an object pixel (~90 % of the pixels are room)
    depth_weight: float = 1.0
    seed: int = 0
    threads: int = 2
    checkpoint_every: int = 100


def balanced_weights(labels: np.ndarray, n_classes: int, cap: float = 10.0):
    """Cross-entropy class weights sqrt(median frequency / frequency), in [1/cap, cap]: small
    objects (a few pixels each) are not drowned by the room and the furniture."""
    import torch

    freq = np.bincount(labels.ravel(), minlength=n_classes).astype(np.float64)
    present = freq > 0
    weights = np.ones(n_classes)
    weights[present] = np.clip(np.sqrt(np.median(freq[present]) / freq[present]), 1 / cap, cap)
    return torch.tensor(weights, dtype=torch.float32)


def crop_origin(object_pixels: np.ndarray, side: int, crop: int, focus: float,
                rng: np.random.Generator) -> tuple[int, int]:
    """The top-left corner of a crop: with probability `focus` (and when the frame shows an object)
    centred on a random object pixel, else uniform; kept inside the frame."""
    hi = side - crop
    if len(object_pixels) and rng.random() < focus:
        r, c = divmod(int(object_pixels[rng.integers(len(object_pixels))]), side)
        jitter = rng.integers(-crop // 4, crop // 4 + 1, 2)
        return (int(np.clip(r - crop // 2 + jitter[0], 0, hi)), int(np.clip(c - crop // 2 + jitter[1], 0, hi)))
    r0, c0 = rng.integers(0, hi + 1, 2)
    return int(r0), int(c0)


def learning_rate(peak: float, progress: float, warmup: float = 0.05) -> float:
    if progress < warmup:
        return peak * (0.1 + 0.9 * progress / warmup)
    return peak * 0.5 * (1 + math.cos(math.pi * min((progress - warmup) / (1 - warmup), 1.0)))


def train(out_dir: Path, frames: FrameSource, cfg: TrainConfig = TrainConfig(), log: Callable[[str], None] = print,
          *, checkpoint: Path | None = None, resume: bool = False,
          calibrate: Callable[[PerceptionUNet], dict] | None = None) -> dict:
    """Train on `frames` (a FrameSet, or a function building one: the time it takes counts against
    `cfg.minutes`) and write the weights to `out_dir`. `calibrate(net)` (e.g. the confirm threshold on
    validation frames, evaluate.calibrate_confirm) returns a dict stored in the card under `calibration`."""
    import torch
    from torch.nn import functional as F

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    start = time.perf_counter()
    data = resolve(frames)
    render_s = time.perf_counter() - start
    log(f"rendered {len(data)} training frames from {len(set(data.floor_plans))} floor plans in {render_s:.0f} s")
    n_cls = len(classes())
    net = PerceptionUNet(n_cls)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    step, spent, history = 0, 0.0, []
    if resume and checkpoint is not None and checkpoint.exists():
        state = torch.load(checkpoint, weights_only=False)
        if state["config"] != asdict(cfg):
            raise ValueError(f"the checkpoint {checkpoint} was made with another config: {state['config']}")
        net.load_state_dict(state["net"])
        opt.load_state_dict(state["opt"])
        step, spent, history = state["step"], state["seconds"], state["history"]
        log(f"resumed from {checkpoint} at step {step} ({spent:.0f} s of training spent)")

    def save_checkpoint() -> None:
        if checkpoint is not None:
            checkpoint.parent.mkdir(parents=True, exist_ok=True)
            torch.save({"net": net.state_dict(), "opt": opt.state_dict(), "step": step, "config": asdict(cfg),
                        "seconds": spent + time.perf_counter() - t0, "history": history}, checkpoint)

    rgb = torch.from_numpy(data.rgb)
    labels = torch.from_numpy(data.labels.astype(np.int64))
    log_depth = torch.from_numpy(np.log(np.maximum(data.depth, MIN_DEPTH)))
    prior_all = ray_prior(data.horizons, data.camera_heights, data.rgb.shape[1])
    class_weight = balanced_weights(data.labels, n_cls)
    objects = [np.flatnonzero(f.ravel()) for f in data.labels]  # per frame, the object pixels (crop centres)
    side = data.rgb.shape[1]
    per_epoch = math.ceil(len(data) / cfg.batch)
    total = per_epoch * cfg.epochs
    budget = max(cfg.minutes * 60 - render_s, 1.0)
    t0 = time.perf_counter()
    net.train()
    sums = np.zeros(2)
    while step < total:
        epoch, b = divmod(step, per_epoch)
        order = np.random.default_rng([cfg.seed, epoch]).permutation(len(data))
        rng = np.random.default_rng([cfg.seed, epoch, b])
        idx = order[b * cfg.batch:(b + 1) * cfg.batch]
        xs, ps, ys, zs = [], [], [], []
        for i in idx:
            r0, c0 = crop_origin(objects[i], side, cfg.crop, cfg.focus, rng)
            r, c = slice(r0, r0 + cfg.crop), slice(c0, c0 + cfg.crop)
            parts = [rgb[i, r, c], prior_all[i, :, r, c], labels[i, r, c], log_depth[i, r, c]]
            if rng.random() < 0.5:
                parts = [parts[0].flip(1), parts[1].flip(-1), parts[2].flip(-1), parts[3].flip(-1)]
            for acc, part in zip((xs, ps, ys, zs), parts, strict=True):
                acc.append(part)
        x, prior, y, z = normalise(torch.stack(xs)), torch.stack(ps), torch.stack(ys), torch.stack(zs)
        logits, residual = net(net_input(x, prior))
        seg_loss = F.cross_entropy(logits, y, weight=class_weight)
        depth_loss = (log_depth_of(residual, prior) - z).abs().mean()
        progress = max(step / total, (spent + time.perf_counter() - t0) / budget)
        for group in opt.param_groups:
            group["lr"] = learning_rate(cfg.lr, progress)
        opt.zero_grad()
        (seg_loss + cfg.depth_weight * depth_loss).backward()
        opt.step()
        step += 1
        sums += (float(seg_loss.detach()), float(depth_loss.detach()))
        if step % cfg.checkpoint_every == 0 or step == total or progress >= 1.0:
            n = (step - 1) % cfg.checkpoint_every + 1
            history.append({"step": step, "ce": round(sums[0] / n, 4), "log_depth_l1": round(sums[1] / n, 4),
                            "seconds": round(spent + time.perf_counter() - t0)})
            log(f"step {step}/{total}: ce {sums[0] / n:.3f}  log-depth L1 {sums[1] / n:.3f}  "
                f"({spent + time.perf_counter() - t0:.0f} s)")
            sums[:] = 0
            save_checkpoint()
        if progress >= 1.0:
            log("time budget reached")
            break
    seconds = spent + time.perf_counter() - t0
    net.eval()
    card = {"trained_on": data.source, "train_frames": len(data), "train_floor_plans": len(set(data.floor_plans)),
            "steps": step, "planned_steps": total, "train_seconds": round(seconds), "render_seconds": round(render_s),
            "config": asdict(cfg), "history": history}
    if calibrate is not None:
        card["calibration"] = calibrate(net)
        log(f"calibration: {card['calibration']}")
    save(net, out_dir, card)
    log(f"wrote {out_dir}")
    return card
