"""Fine-tuning of the slot reader (model/reader.py) on the ALFRED examples of the dataset.

One reader per input kind: goal-only (`steps=False`) or goal + step-by-step (`steps=True`). The
frozen MiniLM runs the lower layers under no_grad; the reader's copy of the top layers and its slot
heads are trained with cross-entropy on the first goal's slots. Seeded, a fixed step count, a
checkpoint (model, optimiser, RNG, step) every `checkpoint_every` steps, resumed automatically, so
an interrupted run ends with the same weights as an uninterrupted one.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.model.fusion import Fusion
from robogpt_planner.model.program import IGNORE, SLOTS, goal_from_dict, program_labels
from robogpt_planner.model.reader import READER_SLOTS, ReaderConfig, SlotReader
from robogpt_planner.training import checkpoint
from robogpt_planner.training.examples import is_holdout

READER_SOURCES = ("alfred", "alfred+noise")
CHECKPOINT = "reader_checkpoint.pt"


@dataclass(frozen=True)
class ReaderTrainConfig:
    seed: int = 0
    epochs: int = 3
    batch_size: int = 32
    lr: float = 8e-5          # the MiniLM layers
    head_lr: float = 2e-3     # queries and slot heads
    weight_decay: float = 0.01
    warmup_steps: int = 100
    threads: int = 1
    checkpoint_every: int = 200
    holdout: float = 0.02
    max_steps: int | None = None


@dataclass(frozen=True)
class ReaderExample:
    id: str
    goal: str
    steps: tuple[str, ...]
    labels: list


def read_reader_examples(path: str | Path, steps: bool) -> list[ReaderExample]:
    """The single-goal ALFRED examples (and their noisy rewrites) of one input kind."""
    out = []
    with Path(path).open(encoding="utf-8") as fh:
        for line in fh:
            row = json.loads(line)
            if row.get("source") not in READER_SOURCES or bool(row["steps"]) != steps or len(row["program"]) != 1:
                continue
            goals = [goal_from_dict({k: v for k, v in g.items() if v is not None}) for g in row["program"]]
            out.append(ReaderExample(row["id"], row["instruction"], tuple(row["steps"]), program_labels(goals)))
    return out


def first_goal_targets(labels: list) -> Tensor:
    """[B, len(READER_SLOTS)] labels of each example's first goal (rows as program_labels)."""
    idx = [SLOTS.index(s) for s in READER_SLOTS]
    return torch.tensor([[int(row[0][i]) for i in idx] for row in labels], dtype=torch.long)


def reader_loss(logits: dict[str, Tensor], target: Tensor) -> Tensor:
    total = target.new_zeros((), dtype=torch.float32)
    for i, s in enumerate(READER_SLOTS):
        y = target[:, i]
        if (y != IGNORE).any():
            total = total + nn.functional.cross_entropy(logits[s], y, ignore_index=IGNORE)
    return total


def _order(examples: list[ReaderExample], batch_size: int, seed: int, epoch: int) -> list[list[int]]:
    """Shuffled batches of similar length (a fixed order for each seed and epoch)."""
    rng = np.random.default_rng([seed, epoch, 7])
    order = rng.permutation(len(examples))
    size = [len(e.goal) + sum(len(s) for s in e.steps) for e in examples]
    chunk = batch_size * 50
    groups = []
    for start in range(0, len(order), chunk):
        part = sorted(order[start:start + chunk], key=lambda i: size[i])
        groups += [part[j:j + batch_size] for j in range(0, len(part), batch_size)]
    return [groups[k] for k in rng.permutation(len(groups))]


def _lr_scale(step: int, total: int, warmup: int) -> float:
    if step < warmup:
        return (step + 1) / warmup
    return max(0.0, (total - step) / max(1, total - warmup))


@torch.no_grad()
def reader_accuracy(reader: SlotReader, encoder: TextEncoder, examples: list[ReaderExample],
                    batch_size: int = 64) -> dict[str, float]:
    """Accuracy per slot and of all slots together (argmax, unconstrained) on `examples`."""
    reader.eval()
    hits = dict.fromkeys(READER_SLOTS, 0)
    seen = dict.fromkeys(READER_SLOTS, 0)
    whole = 0
    for start in range(0, len(examples), batch_size):
        chunk = examples[start:start + batch_size]
        (hidden,), pad = encoder.hidden([(e.goal, e.steps or None) for e in chunk], [reader.cfg.from_layer])
        logits = reader(hidden, pad)
        y = first_goal_targets([e.labels for e in chunk])
        ok = torch.ones(len(chunk), dtype=torch.bool)
        for i, s in enumerate(READER_SLOTS):
            valid = y[:, i] >= 0
            right = (logits[s].argmax(-1) == y[:, i]) | ~valid
            hits[s] += int((right & valid).sum())
            seen[s] += int(valid.sum())
            ok &= right
        whole += int(ok.sum())
    reader.train()
    out = {s: hits[s] / seen[s] for s in READER_SLOTS if seen[s]}
    out["all"] = whole / max(1, len(examples))
    return out


def train_reader(dataset: str | Path, work_dir: str | Path, *, steps: bool, cfg: ReaderTrainConfig = ReaderTrainConfig(),
                 reader_cfg: ReaderConfig = ReaderConfig(), encoder: TextEncoder | None = None, resume: bool = True,
                 log: Callable[[str], None] = print,
                 progress: Callable[[int, int, float], None] | None = None) -> tuple[SlotReader, dict]:
    """Train one reader; returns it (eval mode) and what to record about the run."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    work = Path(work_dir)
    work.mkdir(parents=True, exist_ok=True)
    examples = read_reader_examples(dataset, steps)
    train_set = [e for e in examples if not is_holdout(e.id, cfg.holdout)]
    held = [e for e in examples if is_holdout(e.id, cfg.holdout)]
    if not train_set:
        raise ValueError(f"no ALFRED {'goal + steps' if steps else 'goal-only'} examples in {dataset}")
    encoder = encoder or TextEncoder()
    torch.manual_seed(cfg.seed)
    reader = SlotReader(reader_cfg)
    reader.init_from_minilm(encoder.model.state_dict())
    body = [p for n, p in reader.named_parameters() if n.startswith("blocks.")]
    rest = [p for n, p in reader.named_parameters() if not n.startswith("blocks.")]
    opt = torch.optim.AdamW([{"params": body, "lr": cfg.lr}, {"params": rest, "lr": cfg.head_lr}],
                            weight_decay=cfg.weight_decay)
    base = [cfg.lr, cfg.head_lr]
    per_epoch = math.ceil(len(train_set) / cfg.batch_size)
    total = per_epoch * cfg.epochs if cfg.max_steps is None else min(cfg.max_steps, per_epoch * cfg.epochs)
    step, ckpt = 0, work / CHECKPOINT
    if resume and ckpt.exists():
        step = checkpoint.resume(ckpt, reader, opt)
        log(f"resumed the reader from step {step}")
    log(f"reader ({'goal + steps' if steps else 'goal only'}, {reader_cfg.n_layers} layers): "
        f"{len(train_set)} training examples, {len(held)} held out, {per_epoch} steps/epoch, {total} steps")
    reader.train()
    start, loss_avg = time.time(), float("nan")
    while step < total:
        epoch, skip = divmod(step, per_epoch)
        for group in _order(train_set, cfg.batch_size, cfg.seed, epoch)[skip:]:
            chunk = [train_set[i] for i in group]
            scale = _lr_scale(step, total, cfg.warmup_steps)
            for g, lr in zip(opt.param_groups, base, strict=True):
                g["lr"] = lr * scale
            (hidden,), pad = encoder.hidden([(e.goal, e.steps or None) for e in chunk], [reader_cfg.from_layer])
            loss = reader_loss(reader(hidden.clone(), pad), first_goal_targets([e.labels for e in chunk]))
            loss_avg = checkpoint.smoothed(loss_avg, checkpoint.optimise(loss, reader, opt))
            step += 1
            if progress is not None:
                progress(step, total, loss_avg)
            if step % cfg.checkpoint_every == 0 or step == total:
                checkpoint.save(ckpt, reader, opt, step)
            if step >= total:
                break
    seconds = time.time() - start
    metrics = reader_accuracy(reader, encoder, held) if held else {}
    log(f"reader held-out accuracy: {json.dumps({k: round(v, 4) for k, v in metrics.items()})}")
    reader.eval()
    info = {"train": asdict(cfg), "steps": step, "train_seconds_this_run": round(seconds, 1),
            "examples": len(train_set), "holdout_accuracy": metrics}
    return reader, info


# the reader depths and epochs of the shipped weights, and the fusion of each input kind (the
# reader's and the template's share at the first goal), measured on ALFRED valid_seen and
# generalization_dev (docs/planner_model.md)
DEFAULT_LAYERS = {"goal": 6, "steps": 2}
DEFAULT_EPOCHS = {"goal": 3, "steps": 1}
# both kinds: the template alone, alpha 0.7 (valid_seen goal-only 78.2 / 78.9 / 78.5 / 78.0 % at
# alpha 0.5 / 0.7 / 0.85 / 1; with steps 89.0 / 89.1 / 89.1 % at 0.7 / 0.85 / 1). Neither reader
# added to the earlier template (before its role words): goal-only 79.0 % with a 6-layer goal reader
# (1,400 of its 2,298 steps) against 78.8 %; goal + steps 85.5 % with the 2-layer steps reader
# (reader_share 0.3-0.5) against 85.7 % (docs/planner_model.md)
DEFAULT_FUSION = {"goal": Fusion(alpha=0.7, reader_share=0.0, template_beta=3.0),
                  "steps": Fusion(alpha=0.7, reader_share=0.0, template_beta=3.0)}


def train_readers(dataset: str | Path, out_dir: str | Path, work_dir: str | Path, *,
                  kinds: tuple[str, ...] = (), cfg: ReaderTrainConfig = ReaderTrainConfig(),
                  epochs: dict[str, int] | None = None, layers: dict[str, int] | None = None,
                  fusion: dict[str, Fusion] | None = None, encoder: TextEncoder | None = None, resume: bool = True,
                  log: Callable[[str], None] = print,
                  progress: Callable[[int, int, float], None] | None = None) -> dict[str, dict]:
    """Train the readers of `kinds` (none by default: the shipped weights fuse the template alone;
    each reader is resumable in its own folder under `work_dir`) and write them, with the fusion
    weights of both input kinds, beside the planner weights in `out_dir`."""
    from robogpt_planner.model.weights import save_readers

    if kinds:
        encoder = encoder or TextEncoder()
    epochs, layers, fusion = epochs or DEFAULT_EPOCHS, layers or DEFAULT_LAYERS, fusion or DEFAULT_FUSION
    trained: dict[str, tuple[SlotReader, dict]] = {}
    for kind in kinds:
        run_cfg = ReaderTrainConfig(**{**asdict(cfg), "epochs": epochs[kind]})
        if not any(not is_holdout(e.id, cfg.holdout) for e in read_reader_examples(dataset, kind == "steps")):
            log(f"no ALFRED examples for the {kind} reader: not trained")
            continue
        reader, info = train_reader(dataset, Path(work_dir) / f"reader_{kind}", steps=kind == "steps", cfg=run_cfg,
                                    reader_cfg=ReaderConfig(n_layers=layers[kind]), encoder=encoder, resume=resume,
                                    log=log, progress=progress)
        trained[kind] = (reader, info)
    save_readers(trained, fusion, out_dir)
    return {k: v[1] for k, v in trained.items()}
