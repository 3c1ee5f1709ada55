"""The trained planner at inference: MiniLM encoder + planner network (+ the slot reader of the
input's kind, fused at the first goal) + constrained decoding."""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import torch
from robogpt_planner.model.decode import Decoded, decode
from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.model.reader import READER_SLOTS
from robogpt_planner.model.weights import DEFAULT_DIR, load_readers, load_weights

LAST = 6  # MiniLM's last layer: the decoder reads its states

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
        self.readers = load_readers(weights_dir)
        self.encoder = encoder or TextEncoder()

    def reader_for(self, steps: Sequence[str] | None):
        """The slot reader (and its fusion weight) for this kind of input, or None."""
        return self.readers.get("steps" if steps else "goal")

    @torch.inference_mode()
    def read(self, goal: str, steps: Sequence[str] | None):
        """Encoder states [L, 384] for the decoder, and the reader's slot log-probabilities with its
        weight (None, 0 without a reader), from one MiniLM pass."""
        found = self.reader_for(steps)
        if found is None:
            return self.encoder.encode([(goal, steps)])[0], None, 0.0
        reader, alpha = found
        (hidden, last), pad = self.encoder.hidden([(goal, steps)], [reader.cfg.from_layer, LAST])
        logits = reader(hidden, pad)
        prior = {s: torch.log_softmax(logits[s][0], -1).numpy() for s in READER_SLOTS}
        return last[0].float().numpy(), prior, alpha

    def predict(self, goal: str, steps: Sequence[str] | None = None) -> Prediction:
        start = time.perf_counter()
        goal = _clean(goal)[:MAX_CHARS]
        steps = [_clean(s) for s in steps or () if _clean(s)] or None
        states, prior, alpha = self.read(goal, steps)
        out = decode(self.net, states, prior, alpha)
        return Prediction(out.goals, out.steps, out.log_prob, time.perf_counter() - start)
