"""The trained planner at inference: MiniLM encoder + planner network (+ the slot reader of the
input's kind, fused at the first goal) + constrained decoding."""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import torch
from robogpt_planner.model.clauses import clauses
from robogpt_planner.model.constrained_decode import Decoded, NoValidPlan, alfred_like, decode_batch, joined
from robogpt_planner.model.encoder import TextEncoder
from robogpt_planner.model.fusion import TemplateReading, mix, template_prior
from robogpt_planner.model.reader import READER_SLOTS
from robogpt_planner.model.weights import DEFAULT_DIR, load_readers, load_weights
from robogpt_planner.slots import without_courtesy

LAST = 6  # MiniLM's last layer: the decoder reads its states

MAX_CHARS = 2000
# a sentence boundary inside the goal text: environment context or a story, which ALFRED's
# one-sentence goals (what the readers and the template learned) never have
_SENTENCE_BREAK = re.compile(r"[.!?;]\s+\S")


def one_sentence(text: str) -> bool:
    return _SENTENCE_BREAK.search(text.strip()) is None


def goal_text(text: str) -> str:
    """The goal as the model reads it: "Hi robot, could you please ...? Thank you!" without the
    courtesy (one sentence of what to do, as ALFRED's are), whitespace collapsed."""
    return without_courtesy(text) or _clean(text)


@dataclass(frozen=True)
class Prediction(Decoded):
    seconds: float = 0.0


def _one_plain_goal(d: Decoded | NoValidPlan) -> bool:
    return not isinstance(d, NoValidPlan) and alfred_like(d)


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

    def _reader(self, steps: Sequence[str] | None):
        """The fine-tuned slot reader fused for this kind of input, if the weights ship one."""
        kind = "steps" if steps else "goal"
        fusion, reader = self.fusion.get(kind), self.readers.get(kind)
        if fusion is None or fusion.alpha == 0 or fusion.reader_share == 0:
            return None
        return reader

    def _prior(self, goal: str, steps: Sequence[str] | None, reading=None, scores=None):
        """The prior of the first goal (reader and/or template log-probabilities; None without
        fusion) and its weight alpha; `scores`, the template's, when already computed."""
        fusion = self.fusion.get("steps" if steps else "goal")
        if fusion is None or fusion.alpha == 0:
            return None, 0.0
        template = None
        if self.template is not None and fusion.needs_template:
            scores = scores if scores is not None else self.template.scores(goal, steps)
            template = template_prior(scores, fusion.template_beta)
        return mix(reading, template, fusion), fusion.alpha

    @torch.inference_mode()
    def read(self, goal: str, steps: Sequence[str] | None):
        """Encoder states [L, 384] for the decoder, the prior of the first goal and its weight
        alpha, from one MiniLM pass."""
        reader = self._reader(steps)
        if reader is None:
            return (self.encoder.encode([(goal, steps)])[0], *self._prior(goal, steps))
        (hidden, last), pad = self.encoder.hidden([(goal, steps)], [reader.cfg.from_layer, LAST])
        logits = reader(hidden, pad)
        reading = {s: torch.log_softmax(logits[s][0], -1).numpy() for s in READER_SLOTS}
        return (last[0].float().numpy(), *self._prior(goal, steps, reading))

    @staticmethod
    def _inputs(goal: str, steps: Sequence[str] | None) -> tuple[str, list[str] | None, bool]:
        """The cleaned goal and steps, and whether the prior is fused (the goal is one sentence)."""
        goal = goal_text(goal)[:MAX_CHARS]
        steps = [_clean(s) for s in steps or () if _clean(s)] or None
        return goal, steps, one_sentence(goal)

    def predict(self, goal: str, steps: Sequence[str] | None = None) -> Prediction:
        """The plan of one instruction. A goal of several sentences (an environment prefix, a story:
        what ALFRED's readers never saw) decodes with the decoder alone. A goal that says its tasks
        in sequence ("..., then ...") is read one clause at a time (`clauses`), unless there are
        steps."""
        start = time.perf_counter()
        goal, steps, fused = self._inputs(goal, steps)
        if not steps:
            (by_clause,) = self._read_by_clause([goal])
            if by_clause is not None:
                return by_clause
        if fused:
            states, prior, alpha = self.read(goal, steps)
        else:
            states, prior, alpha = self.encoder.encode([(goal, steps)])[0], None, 0.0
        decoded = decode_batch(self.net, [states], [prior], [alpha])
        out = self._goal_text_decides([(goal, steps)], [states], [(prior, alpha)], decoded)[0]
        if isinstance(out, NoValidPlan):
            raise out
        return Prediction(out.goals, out.steps, out.log_prob, time.perf_counter() - start)

    def _goal_text_decides(self, inputs: Sequence[tuple[str, Sequence[str] | None]], states: Sequence,
                           priors: Sequence[tuple], decoded: list[Decoded | NoValidPlan]) -> list[Decoded | NoValidPlan]:
        """With steps, the decoder sometimes reads a second goal (or a count) into the steps of one
        ALFRED task, and then nothing is fused. How many goals an instruction holds is for its goal
        text to say: where that text, read alone, is one plain goal, the prior is fused into the
        reading with steps after all (a second MiniLM pass and decode, for those inputs only)."""
        redo = [j for j, ((_, steps), (prior, _), d) in enumerate(zip(inputs, priors, decoded, strict=True))
                if steps and prior is not None and not _one_plain_goal(d)]
        if not redo:
            return decoded
        alone = decode_batch(self.net, self.encoder.encode([(inputs[j][0], None) for j in redo]),
                             [None] * len(redo), [0.0] * len(redo))
        again = [j for j, a in zip(redo, alone, strict=True) if _one_plain_goal(a)]
        if again:
            fused = decode_batch(self.net, [states[j] for j in again], [priors[j][0] for j in again],
                                 [priors[j][1] for j in again], one_goal=[True] * len(again))
            decoded = list(decoded)
            for j, d in zip(again, fused, strict=True):
                decoded[j] = d
        return decoded

    def _read_by_clause(self, goals: Sequence[str]) -> list[Prediction | None]:
        """Per goal text that says its tasks in sequence (`clauses`), its goals read one clause at
        a time and joined; None where it names no sequence or a clause has no valid reading."""
        split = [clauses(g) for g in goals]
        flat = [(c, None) for parts in split if len(parts) > 1 for c in parts]
        read = iter(self.predict_batch(flat, by_clause=False) if flat else ())
        out: list[Prediction | None] = []
        for parts in split:
            if len(parts) < 2:
                out.append(None)
                continue
            got = [next(read) for _ in parts]
            try:
                d = joined(got)
            except NoValidPlan:
                out.append(None)
                continue
            out.append(Prediction(d.goals, d.steps, d.log_prob, sum(g.seconds for g in got)))
        return out

    def predict_batch(self, items: Sequence[tuple[str, Sequence[str] | None]],
                      chunk: int = 32, *, by_clause: bool = True) -> list[Prediction | NoValidPlan]:
        """`predict` for many (goal, steps) inputs: MiniLM reads them in padded chunks of similar
        length (one forward pass each) instead of one by one; the same plans."""
        prepared = [self._inputs(*item) for item in items]
        out: list[Prediction | NoValidPlan | None] = [None] * len(prepared)
        if by_clause:
            todo = [i for i, (_, steps, _) in enumerate(prepared) if not steps]
            for i, d in zip(todo, self._read_by_clause([prepared[i][0] for i in todo]), strict=True):
                out[i] = d
        pending = [i for i, d in enumerate(out) if d is None]
        for i in pending:
            if prepared[i][2] and self._reader(prepared[i][1]):  # a shipped reader reads one at a time
                out[i] = self._decode_one(*prepared[i][:2])
        batched = [i for i in pending if out[i] is None]
        batched.sort(key=lambda i: len(prepared[i][0]) + sum(len(s) for s in prepared[i][1] or ()))
        for k in range(0, len(batched), chunk):
            idx = batched[k:k + chunk]
            start = time.perf_counter()
            states = self.encoder.encode([prepared[i][:2] for i in idx])
            fused = [i for i in idx if prepared[i][2]]
            scores = dict(zip(fused, self.template.scores_batch([prepared[i][:2] for i in fused]))) \
                if self.template is not None and fused else {}
            priors = [self._prior(*prepared[i][:2], scores=scores.get(i)) if prepared[i][2] else (None, 0.0)
                      for i in idx]
            decoded = decode_batch(self.net, states, [p for p, _ in priors], [a for _, a in priors])
            decoded = self._goal_text_decides([prepared[i][:2] for i in idx], states, priors, decoded)
            share = (time.perf_counter() - start) / len(idx)
            for i, d in zip(idx, decoded, strict=True):
                out[i] = d if isinstance(d, NoValidPlan) else Prediction(d.goals, d.steps, d.log_prob, share)
        return out

    def _decode_one(self, goal: str, steps: list[str] | None) -> Prediction | NoValidPlan:
        try:
            return self.predict(goal, steps)
        except NoValidPlan as exc:
            return exc
