"""Supervised fine-tuning of the planner network: cross-entropy on every slot, seeded, resumable.

`train()` encodes whatever inputs the state cache lacks, then runs a fixed number of epochs over
the dataset (a fixed step count, so the same seed and thread count rebuild the same weights),
writing a checkpoint (model, optimiser, RNG, step) every `checkpoint_every` steps, and finally the
weights (`planner.safetensors`) and their config (`planner.json`).
"""

from __future__ import annotations

import hashlib
import json
import math
import random
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.model.network import NetConfig, PlannerNet
from robogpt_planner.model.program import IGNORE, SLOTS, vocab
from robogpt_planner.model.weights import save_weights
from robogpt_planner.training import checkpoint
from robogpt_planner.training.examples import Example, batches, is_holdout, n_batches, read_examples
from robogpt_planner.training.state_cache import StateCache
from robogpt_planner.type_names import names as type_names

CHECKPOINT = "checkpoint.pt"


@dataclass(frozen=True)
class TrainConfig:
    seed: int = 0
    epochs: int = 4
    batch_size: int = 64
    lr: float = 2e-3
    weight_decay: float = 0.01
    warmup_steps: int = 300
    threads: int = 2
    checkpoint_every: int = 500
    holdout: float = 0.02
    max_steps: int | None = None  # cut short (tests); None = all epochs


@dataclass
class TrainResult:
    steps: int
    seconds: float
    final_loss: float
    holdout: dict[str, float] = field(default_factory=dict)


def type_phrases() -> list[str]:
    """What each type is called, for the name embeddings of the type table ("key chain")."""
    return [type_names(t)[0] if type_names(t) else t for t in vocab().types]


def loss_fn(logits: dict[str, Tensor], target: Tensor) -> Tensor:
    """Sum over slots of the mean cross-entropy (IGNORE where a slot does not apply)."""
    total = logits["task"].new_zeros(())
    for i, s in enumerate(SLOTS):
        y = target[..., i]
        if (y != IGNORE).any():
            total = total + nn.functional.cross_entropy(logits[s].flatten(0, 1), y.flatten(), ignore_index=IGNORE)
    return total


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def lr_at(step: int, total: int, cfg: TrainConfig) -> float:
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    progress = (step - cfg.warmup_steps) / max(1, total - cfg.warmup_steps)
    return cfg.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(1.0, progress))))


def file_sha(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@torch.no_grad()
def slot_accuracy(net: PlannerNet, examples: list[Example], cache: StateCache, batch_size: int = 256) -> dict[str, float]:
    """Teacher-forced accuracy per slot and of whole programs on held-out examples."""
    net.eval()
    hits = dict.fromkeys(SLOTS, 0)
    seen = dict.fromkeys(SLOTS, 0)
    whole = 0
    for batch in batches(examples, cache, batch_size, seed=0, epoch=0):
        logits = net(net.memory(batch["memory"]), batch["pad"], batch["prev"])
        y = batch["target"]
        ok_all = torch.ones(y.shape[0], dtype=torch.bool)
        for i, s in enumerate(SLOTS):
            valid = y[..., i] >= 0
            right = (logits[s].argmax(-1) == y[..., i]) | ~valid
            hits[s] += int((right & valid).sum())
            seen[s] += int(valid.sum())
            ok_all &= right.all(dim=1)
        whole += int(ok_all.sum())
    net.train()
    out = {s: hits[s] / seen[s] for s in SLOTS if seen[s]}
    out["program"] = whole / max(1, len(examples))
    return out


def train(dataset: str | Path, cache_dir: str | Path, out_dir: str | Path, work_dir: str | Path, *,
          cfg: TrainConfig = TrainConfig(),
          net_cfg: NetConfig | None = None, encoder: TextEncoder | None = None, resume: bool = True,
          log: Callable[[str], None] = print, progress: Callable[[int, int, float], None] | None = None) -> TrainResult:
    torch.set_num_threads(cfg.threads)
    seed_everything(cfg.seed)
    dataset, out, work = Path(dataset), Path(out_dir), Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    examples = read_examples(dataset)
    train_set = [e for e in examples if not is_holdout(e.id, cfg.holdout)]
    held = [e for e in examples if is_holdout(e.id, cfg.holdout)]
    cache = StateCache(cache_dir)
    todo = cache.missing([(e.goal, e.steps or None) for e in examples])
    encoder = encoder or TextEncoder()
    if todo:
        log(f"encoding {len(todo)} inputs with MiniLM")
        cache.add(encoder, todo)
    names = torch.from_numpy(encoder.embed_phrases(type_phrases()))
    seed_everything(cfg.seed)
    net = PlannerNet(net_cfg or NetConfig(), names)
    opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    per_epoch = n_batches(len(train_set), cfg.batch_size)
    total = per_epoch * cfg.epochs if cfg.max_steps is None else min(cfg.max_steps, per_epoch * cfg.epochs)
    step, ckpt = 0, work / CHECKPOINT
    if resume and ckpt.exists():
        step = checkpoint.resume(ckpt, net, opt)
        log(f"resumed from step {step}")
    log(f"{len(train_set)} training examples, {len(held)} held out, {per_epoch} steps/epoch, {total} steps")
    net.train()
    start, loss_avg = time.time(), float("nan")
    while step < total:
        epoch, skip = divmod(step, per_epoch)
        for batch in batches(train_set, cache, cfg.batch_size, cfg.seed, epoch, skip=skip):
            for group in opt.param_groups:
                group["lr"] = lr_at(step, total, cfg)
            logits = net(net.memory(batch["memory"]), batch["pad"], batch["prev"])
            loss = loss_fn(logits, batch["target"])
            loss_avg = checkpoint.smoothed(loss_avg, checkpoint.optimise(loss, net, opt))
            step += 1
            if progress is not None:
                progress(step, total, loss_avg)
            if step % cfg.checkpoint_every == 0 or step == total:
                checkpoint.save(ckpt, net, opt, step)
            if step >= total:
                break
    seconds = time.time() - start
    metrics = slot_accuracy(net, held, cache) if held else {}
    log(f"held-out accuracy: {json.dumps({k: round(v, 4) for k, v in metrics.items()})}")
    info = {"train": asdict(cfg), "steps": step, "train_seconds_this_run": round(seconds, 1),
            "dataset_sha256": file_sha(dataset), "examples": len(train_set), "holdout_accuracy": metrics,
            "types": list(vocab().types)}
    save_weights(net, out, info)
    return TrainResult(step, seconds, loss_avg, metrics)
