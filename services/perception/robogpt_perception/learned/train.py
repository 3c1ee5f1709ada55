"""Train the `learned` backend's two networks on the frames given (`robogpt train perception` renders
them with the built-in simulator: the CLI's builders/perception_frames.py).

Segmentation first: PixelNet on the distinct colours of the training pixels (train_pixel_net,
a few seconds). Depth: random 96 x 96 crops (and left-right flips) of 150 x 150 frames, batch 16, Adam; the learning rate
warms up over the first 5% and then follows a cosine to zero over the run's progress, progress
being the larger of steps done / steps planned and time spent / `minutes`, so a run cut short by
its time budget still ends annealed; L1 on log-depth (the depth net sees the frame's floor prior, model.py). CPU, one thread
by default. The result is written as safetensors + card.json (see model.py).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from robogpt_perception.learned.data import FrameSet, FrameSource, resolve
from robogpt_perception.learned.model import (
    MIN_DEPTH,
    PRIOR_CHANNELS,
    PixelNet,
    TinyUNet,
    classes,
    code_colours,
    colour_codes,
    depth_input,
    log_depth_of,
    load,
    normalise,
    ray_prior,
    save,
)


@dataclass(frozen=True)
class TrainConfig:
    # how the caller builds the training frames (recorded in the weights card; train() takes the frames)
    views_per_world: int = 3
    epochs: int = 10
    minutes: float = 15.0
    batch: int = 16
    crop: int = 96
    lr: float = 3e-3
    seed: int = 0
    threads: int = 1
    max_worlds: int | None = None
    pixel_steps: int = 3000
    pixel_lr: float = 3e-3
    pixel_jitter: int = 4  # colour levels of uniform noise on PixelNet's training colours
    pixel_copies: int = 8  # jittered copies of every colour per step


def balanced_weights(labels: np.ndarray, n_classes: int, cap: float = 10.0):
    """Cross-entropy class weights sqrt(median frequency / frequency), in [1/cap, cap]: small
    objects (a few pixels each) are not drowned by the room and the furniture."""
    import torch

    freq = np.bincount(labels.ravel(), minlength=n_classes).astype(np.float64)
    present = freq > 0
    weights = np.ones(n_classes)
    weights[present] = np.clip(np.sqrt(np.median(freq[present]) / freq[present]), 1 / cap, cap)
    return torch.tensor(weights, dtype=torch.float32)


def learning_rate(peak: float, progress: float, warmup: float = 0.05) -> float:
    if progress < warmup:
        return peak * (0.1 + 0.9 * progress / warmup)
    return peak * 0.5 * (1 + math.cos(math.pi * min((progress - warmup) / (1 - warmup), 1.0)))


def colour_table(rgb: np.ndarray, labels: np.ndarray, n_classes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every distinct (colour code, class) pair of the frames, with its pixel count."""
    pairs, counts = np.unique(colour_codes(rgb).ravel() * n_classes + labels.ravel(), return_counts=True)
    return pairs // n_classes, pairs % n_classes, counts


def train_pixel_net(rgb: np.ndarray, labels: np.ndarray, cfg: TrainConfig, log: Callable[[str], None]) -> tuple:
    """Fit PixelNet on the training pixels. A pixel's input is its colour alone, so the pixels
    collapse to their distinct (colour, class) pairs; each pair's loss is weighted by its pixel
    count times the class-balancing weight, mixed half and half with a uniform weight per pair so
    rare colours are learnt too. Every step sees `pixel_copies` copies of each colour, each moved by
    uniform integer noise of up to `pixel_jitter` levels per channel (the renderer's colours of
    different classes are at least 3 levels apart), so colours a little off still classify.
    Full batch, Adam, cosine schedule."""
    import torch
    from torch.nn import functional as F

    n = len(classes())
    codes, cls, counts = colour_table(rgb, labels, n)
    class_weight = balanced_weights(labels, n).numpy()
    w = counts * class_weight[cls]
    w = 0.5 * w / w.sum() + 0.5 / len(w)
    x, y, w = code_colours(codes), torch.from_numpy(cls.astype(np.int64)), torch.tensor(w, dtype=torch.float32)
    copies = max(cfg.pixel_copies, 1)
    xr, yr, wr = x.repeat(copies, 1), y.repeat(copies), w.repeat(copies) / copies
    net = PixelNet(n)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.pixel_lr)
    loss = torch.tensor(0.0)
    for step in range(cfg.pixel_steps):
        for group in opt.param_groups:
            group["lr"] = learning_rate(cfg.pixel_lr, step / cfg.pixel_steps)
        xj = xr
        if cfg.pixel_jitter > 0:
            xj = xr + torch.randint(-cfg.pixel_jitter, cfg.pixel_jitter + 1, xr.shape).float() / 127.5
        loss = (F.cross_entropy(net(xj), yr, reduction="none") * wr).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        fit = float((net(x).argmax(1) == y).float().mean())
    log(f"pixel net: {len(codes)} distinct colours of {len(np.unique(cls))} classes, "
        f"weighted ce {float(loss.detach()):.4f}, colours fitted {fit:.3f}")
    return net.eval(), {"colours": len(codes), "classes_seen": int(len(np.unique(cls))),
                        "steps": cfg.pixel_steps, "weighted_ce": round(float(loss.detach()), 5), "colours_fitted": fit}


def train(out_dir: Path, frames: FrameSource, cfg: TrainConfig = TrainConfig(), log: Callable[[str], None] = print,
          keep_depth: Path | None = None) -> dict:
    """Train both networks on `frames` (a FrameSet, or a function building one: it is called after
    the `keep_depth` weights load, and the time it takes counts against `cfg.minutes`) and write them
    to `out_dir`. With `keep_depth` (a weights folder), only PixelNet is trained; the depth net and
    its training record are taken from that folder."""
    import torch

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    start = time.perf_counter()
    kept = None
    if keep_depth is not None:
        _, kept_depth, kept = load(keep_depth)  # fails early on weights of another layout
    data = resolve(frames)
    log(f"rendered {len(data)} training frames from {len(set(data.floor_plans))} floor plans "
        f"in {time.perf_counter() - start:.0f} s")
    t = time.perf_counter()
    seg, pixel_card = train_pixel_net(data.rgb, data.labels, cfg, log)
    log(f"pixel net trained in {time.perf_counter() - t:.0f} s")
    if kept is not None:
        card = {**{k: v for k, v in kept.items() if k not in ("eval", "classes", "widths", "input_side",
                                                             "depth_prior", "segmentation")},
                "pixel_net": {**pixel_card, "config": asdict(cfg), "seconds": round(time.perf_counter() - start)},
                "depth_kept_from": str(keep_depth)}
        save(seg.eval(), kept_depth.eval(), out_dir, card)
        log(f"wrote {out_dir} (depth net kept from {keep_depth})")
        return card
    depth, step, history = train_depth_net(data, cfg, log, start)
    card = {"trained_on": data.source,
            "train_frames": len(data), "train_floor_plans": len(set(data.floor_plans)), "steps": step,
            "seconds": round(time.perf_counter() - start), "config": asdict(cfg), "pixel_net": pixel_card,
            "history": history}
    save(seg.eval(), depth.eval(), out_dir, card)
    log(f"wrote {out_dir}")
    return card


def train_depth_net(data: FrameSet, cfg: TrainConfig, log: Callable[[str], None], start: float) -> tuple:
    """The depth U-Net on random crops of the frames, within what is left of `cfg.minutes` since `start`."""
    import torch

    rgb = torch.from_numpy(data.rgb)
    log_depth = torch.from_numpy(np.log(np.maximum(data.depth, MIN_DEPTH)))
    prior_all = ray_prior(data.horizons, data.camera_heights, data.rgb.shape[1])
    depth = TinyUNet(1, in_channels=3 + PRIOR_CHANNELS)
    opt = torch.optim.Adam(depth.parameters(), lr=cfg.lr)
    steps_per_epoch = math.ceil(len(data) / cfg.batch)
    total = steps_per_epoch * cfg.epochs
    rng = np.random.default_rng(cfg.seed)
    side = data.rgb.shape[1]
    train_start = time.perf_counter()
    budget = max(cfg.minutes * 60 - (train_start - start), 1.0)
    step = 0
    progress = 0.0
    history = []
    for epoch in range(cfg.epochs):
        order = rng.permutation(len(data))
        depth_sum = 0.0
        for b in range(steps_per_epoch):
            idx = torch.from_numpy(order[b * cfg.batch:(b + 1) * cfg.batch])
            r0, c0 = (int(v) * 2 for v in rng.integers(0, (side - cfg.crop) // 2 + 1, 2))  # even: outputs align
            sl = (idx, slice(r0, r0 + cfg.crop), slice(c0, c0 + cfg.crop))
            x = normalise(rgb[sl])
            prior = prior_all[idx][..., sl[1], sl[2]]
            z = log_depth[sl][:, ::2, ::2]
            if rng.random() < 0.5:
                x, prior, z = x.flip(-1), prior.flip(-1), z.flip(-1)
            depth_loss = (log_depth_of(depth(depth_input(x, prior)), prior) - z).abs().mean()
            progress = max(step / total, (time.perf_counter() - train_start) / budget)
            for group in opt.param_groups:
                group["lr"] = learning_rate(cfg.lr, progress)
            opt.zero_grad()
            depth_loss.backward()
            opt.step()
            step += 1
            depth_sum += float(depth_loss.detach())
            if progress >= 1.0:
                break
        n = b + 1
        history.append({"epoch": epoch + 1, "steps": n, "log_depth_l1": round(depth_sum / n, 4)})
        log(f"epoch {epoch + 1}: log-depth L1 {depth_sum / n:.3f}  "
            f"({time.perf_counter() - start:.0f} s)")
        if progress >= 1.0:
            if step < total:
                log("time budget reached")
            break
    return depth, step, history
