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
from robogpt_planner.model.fusion import TemplateReading, mix, template_prior
from robogpt_planner.model.reader import READER_SLOTS
from robogpt_planner.model.weights import DEFAULT_DIR, load_readers, load_weights

LAST = 6  # MiniLM's last layer: the decoder reads its states

MAX_CHARS = 2000
# a sentence boundary inside the goal text: environment context or a story, which ALFRED's
# one-sentence goals (what the readers and the template learned) never have
_SENTENCE_BREAK = re.compile(r"[.!?;]\s+\S")


def one_sentence(text: str) -> bool:
    return _SENTENCE_BREAK.search(text.strip()) is None


@dataclass(frozen=True)
class Prediction(Decoded):
    seconds: float = 0.0


def _clean(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


class RoboModel:
    """Load once (seconds), then `predict(goal, steps)` per instruction (tens of milliseconds)."""

    def __init__(self, weights_dir: str | Path = DEFAULT_DIR, *, threads: int = 1, encoder: TextEncoder | None = None,
                 template_models: tuple[Path, Path] | None = None) -> None:
        torch.set_num_threads(threads)
        self.net, self.meta = load_weights(weights_dir)
        self.readers, self.fusion = load_readers(weights_dir)
        self.encoder = encoder or TextEncoder()
        self.template = None
        if any(f.needs_template for f in self.fusion.values()):
            from robogpt_planner.settings import PACKAGE_DATA

            goal_model, steps_model = template_models or (PACKAGE_DATA / "template_goal.npz",
                                                          PACKAGE_DATA / "template_steps.npz")
            self.template = TemplateReading(goal_model, steps_model)

    @torch.inference_mode()
    def read(self, goal: str, steps: Sequence[str] | None):
        """Encoder states [L, 384] for the decoder, the prior of the first goal (reader and/or
        template log-probabilities; None without fusion) and its weight alpha, from one MiniLM pass."""
        kind = "steps" if steps else "goal"
        fusion, reader = self.fusion.get(kind), self.readers.get(kind)
        if fusion is None or fusion.alpha == 0:
            return self.encoder.encode([(goal, steps)])[0], None, 0.0
        reading = None
        if reader is not None and fusion.reader_share > 0:
            (hidden, last), pad = self.encoder.hidden([(goal, steps)], [reader.cfg.from_layer, LAST])
            logits = reader(hidden, pad)
            reading = {s: torch.log_softmax(logits[s][0], -1).numpy() for s in READER_SLOTS}
            states = last[0].float().numpy()
        else:
            states = self.encoder.encode([(goal, steps)])[0]
        template = None
        if self.template is not None and fusion.needs_template:
            template = template_prior(self.template.scores(goal, steps), fusion.template_beta)
        return states, mix(reading, template, fusion), fusion.alpha

    def predict(self, goal: str, steps: Sequence[str] | None = None, *, fuse: bool = True) -> Prediction:
        """The plan of one instruction; `fuse=False` (an environment prefix that may change the
        plan, which ALFRED's readers never saw) decodes with the decoder alone, and so does a goal
        of several sentences."""
        start = time.perf_counter()
        goal = _clean(goal)[:MAX_CHARS]
        steps = [_clean(s) for s in steps or () if _clean(s)] or None
        if fuse and one_sentence(goal):
            states, prior, alpha = self.read(goal, steps)
        else:
            states, prior, alpha = self.encoder.encode([(goal, steps)])[0], None, 0.0
        out = decode(self.net, states, prior, alpha)
        return Prediction(out.goals, out.steps, out.log_prob, time.perf_counter() - start)
