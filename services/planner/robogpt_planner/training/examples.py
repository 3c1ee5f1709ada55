"""Training examples as tensors: cached encoder states in, program label rows out."""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from robogpt_planner.model.encoder import HIDDEN
from robogpt_planner.model.program import IGNORE, SLOTS, goal_from_dict, program_labels
from robogpt_planner.training.state_cache import StateCache, input_key


@dataclass(frozen=True)
class Example:
    id: str
    goal: str
    steps: tuple[str, ...]
    labels: np.ndarray  # [n_goals + 1, n_slots]

    @property
    def key(self) -> str:
        return input_key(self.goal, self.steps or None)


def read_examples(path: str | Path) -> list[Example]:
    """The examples of a built dataset (planning.jsonl)."""
    out = []
    with Path(path).open(encoding="utf-8") as fh:
        for line in fh:
            row = json.loads(line)
            goals = [goal_from_dict({k: v for k, v in g.items() if v is not None}) for g in row["program"]]
            labels = np.asarray(program_labels(goals), dtype=np.int64)
            out.append(Example(row["id"], row["instruction"], tuple(row["steps"]), labels))
    return out


def is_holdout(example_id: str, share: float) -> bool:
    """A stable share of examples kept out of training, by a hash of the id."""
    return (zlib.crc32(example_id.encode()) % 10_000) < share * 10_000


def collate(examples: list[Example], cache: StateCache) -> dict[str, torch.Tensor]:
    states = [cache.get(e.key) for e in examples]
    b, length = len(examples), max(len(s) for s in states)
    mem = np.zeros((b, length, HIDDEN), dtype=np.float32)
    pad = np.ones((b, length), dtype=bool)
    for i, s in enumerate(states):
        mem[i, : len(s)] = s
        pad[i, : len(s)] = False
    t = max(len(e.labels) for e in examples)
    target = np.full((b, t, len(SLOTS)), IGNORE, dtype=np.int64)
    for i, e in enumerate(examples):
        target[i, : len(e.labels)] = e.labels
    prev = np.full_like(target, IGNORE)
    prev[:, 1:] = target[:, :-1]
    return {"memory": torch.from_numpy(mem), "pad": torch.from_numpy(pad),
            "prev": torch.from_numpy(prev), "target": torch.from_numpy(target)}


def batches(examples: list[Example], cache: StateCache, batch_size: int, seed: int, epoch: int,
            skip: int = 0) -> Iterator[dict[str, torch.Tensor]]:
    """Shuffled batches of similar input length (a fixed order for each seed and epoch)."""
    rng = np.random.default_rng([seed, epoch])
    order = rng.permutation(len(examples))
    # sort within chunks of 50 batches by length: little padding, still shuffled
    chunk = batch_size * 50
    groups = []
    for start in range(0, len(order), chunk):
        part = sorted(order[start : start + chunk], key=lambda i: cache.index[examples[i].key][1])
        groups += [part[j : j + batch_size] for j in range(0, len(part), batch_size)]
    for k in rng.permutation(len(groups))[skip:]:
        yield collate([examples[i] for i in groups[k]], cache)


def n_batches(n_examples: int, batch_size: int) -> int:
    chunk = batch_size * 50
    full, rest = divmod(n_examples, chunk)
    return full * 50 + -(-rest // batch_size)
