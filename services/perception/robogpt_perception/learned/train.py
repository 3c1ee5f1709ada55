"""Train the `learned` backend's two networks on simulator frames (`robogpt train perception`).

Random 96 x 96 crops (and left-right flips) of 150 x 150 frames, batch 16, Adam; the learning rate
warms up over the first 5% and then follows a cosine to zero over the run's progress, progress
being the larger of steps done / steps planned and time spent / `minutes`, so a run cut short by
its time budget still ends annealed. Class-balanced cross-entropy on classes, L1 on log-depth (the depth net sees the frame's floor prior, model.py). CPU, one thread
by default. The result is written as safetensors + card.json (see model.py).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from robogpt_perception.learned.model import (
    MIN_DEPTH,
    PRIOR_CHANNELS,
    TinyUNet,
    classes,
    depth_input,
    log_depth_of,
    normalise,
    ray_prior,
    save,
)


@dataclass(frozen=True)
class TrainConfig:
    views_per_world: int = 3
    epochs: int = 10
    minutes: float = 15.0
    batch: int = 16
    crop: int = 96
    lr: float = 3e-3
    seed: int = 0
    threads: int = 1
    max_worlds: int | None = None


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


def train(out_dir: Path, cfg: TrainConfig = TrainConfig(), log: Callable[[str], None] = print) -> dict:
    import torch
    from torch.nn import functional as F

    from robogpt_perception.learned.data import build

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    start = time.perf_counter()
    data = build(held_out=False, views_per_world=cfg.views_per_world, seed=cfg.seed, max_worlds=cfg.max_worlds)
    log(f"rendered {len(data)} training frames from {len(set(data.floor_plans))} floor plans "
        f"in {time.perf_counter() - start:.0f} s")
    rgb = torch.from_numpy(data.rgb)
    log_depth = torch.from_numpy(np.log(np.maximum(data.depth, MIN_DEPTH)))
    labels = torch.from_numpy(data.labels.astype(np.int64))
    class_weight = balanced_weights(data.labels, len(classes()))
    prior_all = ray_prior(data.horizons, data.camera_heights, data.rgb.shape[1])
    seg, depth = TinyUNet(len(classes())), TinyUNet(1, in_channels=3 + PRIOR_CHANNELS)
    params = list(seg.parameters()) + list(depth.parameters())
    opt = torch.optim.Adam(params, lr=cfg.lr)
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
        seg_sum = depth_sum = 0.0
        for b in range(steps_per_epoch):
            idx = torch.from_numpy(order[b * cfg.batch:(b + 1) * cfg.batch])
            r0, c0 = (int(v) * 2 for v in rng.integers(0, (side - cfg.crop) // 2 + 1, 2))  # even: outputs align
            sl = (idx, slice(r0, r0 + cfg.crop), slice(c0, c0 + cfg.crop))
            x = normalise(rgb[sl])
            prior = prior_all[idx][..., sl[1], sl[2]]
            y = labels[sl][:, ::2, ::2]
            z = log_depth[sl][:, ::2, ::2]
            if rng.random() < 0.5:
                x, prior, y, z = x.flip(-1), prior.flip(-1), y.flip(-1), z.flip(-1)
            seg_loss = F.cross_entropy(seg(x), y, weight=class_weight)
            depth_loss = (log_depth_of(depth(depth_input(x, prior)), prior) - z).abs().mean()
            progress = max(step / total, (time.perf_counter() - train_start) / budget)
            for group in opt.param_groups:
                group["lr"] = learning_rate(cfg.lr, progress)
            opt.zero_grad()
            (seg_loss + depth_loss).backward()
            opt.step()
            step += 1
            seg_sum += float(seg_loss.detach())
            depth_sum += float(depth_loss.detach())
            if progress >= 1.0:
                break
        n = b + 1
        history.append({"epoch": epoch + 1, "steps": n, "seg_loss": round(seg_sum / n, 4),
                        "log_depth_l1": round(depth_sum / n, 4)})
        log(f"epoch {epoch + 1}: ce {seg_sum / n:.3f}  log-depth L1 {depth_sum / n:.3f}  "
            f"({time.perf_counter() - start:.0f} s)")
        if progress >= 1.0:
            if step < total:
                log("time budget reached")
            break
    card = {"trained_on": "robogpt_simulator box renderer; ALFRED train_sample500 + valid_seen scenes, "
                          "floor plans whose number is not a multiple of 5",
            "train_frames": len(data), "train_floor_plans": len(set(data.floor_plans)), "steps": step,
            "seconds": round(time.perf_counter() - start), "config": asdict(cfg), "history": history}
    save(seg.eval(), depth.eval(), out_dir, card)
    log(f"wrote {out_dir}")
    return card
