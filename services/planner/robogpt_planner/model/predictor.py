"""The trained planner at inference: MiniLM encoder + planner network + constrained decoding."""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import torch
from robogpt_planner.model.decode import Decoded, decode
from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.model.weights import DEFAULT_DIR, load_weights

MAX_CHARS = 2000


@dataclass(frozen=True)
class Prediction(Decoded):
    seconds: float = 0.0


def _clean(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


class RoboModel:
    """Load once (seconds), then `predict(goal, steps)` per instruction (tens of milliseconds)."""

    def __init__(self, weights_dir: str | Path = DEFAULT_DIR, *, threads: int = 1, encoder: TextEncoder | None = None) -> None:
        torch.set_num_threads(threads)
        self.net, self.meta = load_weights(weights_dir)
        self.encoder = encoder or TextEncoder()

    def predict(self, goal: str, steps: Sequence[str] | None = None) -> Prediction:
        start = time.perf_counter()
        goal = _clean(goal)[:MAX_CHARS]
        steps = [_clean(s) for s in steps or () if _clean(s)] or None
        states = self.encoder.encode([(goal, steps)])[0]
        out = decode(self.net, states)
        return Prediction(out.goals, out.steps, out.log_prob, time.perf_counter() - start)
