"""The template backend's classifier: ALFRED task type and argument slots from the instruction text.

One TF-IDF feature space (word 1-2-grams + character 3-5-grams within words, so typos and case
still match) and one linear SVM per slot (`task_type`, `object`, `parent`, `mrecep`, `toggle`,
`sliced`), trained on ALFRED train. `SlotModel.scores(texts)` gives every class's decision value
per slot; `template_decode.py` picks the best *consistent* combination.

Fitting takes about a minute on two cores, so the fitted parameters are shipped
(`robogpt_planner/data/template_{goal,steps}.npz`, float16 weights, no pickle) and rebuilt with
`python -m robogpt_planner.training.fit_template`, whose `fingerprint` (in the file's meta) ties a
file to the training data it came from.
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from scipy import sparse
from sklearn.feature_extraction.text import TfidfVectorizer

SLOTS = ("task_type", "object", "parent", "mrecep", "toggle", "sliced")
NONE = "None"
FORMAT = "robogpt-template-slots/1"
VECTORIZERS: dict[str, dict[str, Any]] = {
    "word": {"analyzer": "word", "ngram_range": (1, 2), "min_df": 2},
    "char": {"analyzer": "char_wb", "ngram_range": (3, 5), "min_df": 5},
}


_POLITE = re.compile(
    r"\b(?:please|pls|kindly|thank you(?: so much| very much)?|thanks(?: a lot)?|could you(?: please)?|"
    r"would you(?: please)?|can you(?: please)?|would you mind|i would like you to|i'd like you to|"
    r"(?:hi|hello|hey)(?: there)?(?: robot)?|dear robot|be so kind as to|if you don't mind)\b[,!?.]*",
    re.IGNORECASE,
)


def without_courtesy(text: str) -> str:
    """The text without greetings, "please", "could you" or "thank you": what it asks stays."""
    return " ".join(_POLITE.sub(" ", text).split())


_PICKUP = re.compile(r"\b(?:pick|grab|take|get|lift|remove|retrieve|collect|hold)\b")


def _tagged(tag: str, step: str) -> str:
    return " ".join(tag + w for w in re.findall(r"[a-z]+", step))


def step_roles(steps: Sequence[str]) -> str:
    """The steps whose words settle a slot, again as words of their own (`zl` + word, ...): the
    last step (where the object ends up: the receptacle, or the lamp), the one before it (the
    movable receptacle picked up, the object taken out of the microwave), the first and the last
    pick-up step (the object, a knife first when it is sliced). In the plain bag of words, the
    counter walked past weighs as much as the cabinet the object goes into."""
    picks = [s for s in steps if _PICKUP.search(s)]
    roles = [("zl", steps[-1]), ("zm", steps[-2] if len(steps) > 1 else None),
             ("zp", picks[0] if picks else None), ("zq", picks[-1] if len(picks) > 1 else None)]
    return " ".join(_tagged(tag, step) for tag, step in roles if step)


_DESTINATION = frozenset("to in into on onto inside under beneath by at near atop beside next".split())
_PHRASE_END = _DESTINATION | {"from", "with", "off", "out", "and", "then", "while", "after", "before"}


def _phrase(words: Sequence[str], ends: frozenset[str] | set[str]) -> list[str]:
    out = []
    for w in words:
        if w in ends:
            break
        out.append(w)
    return out


def goal_roles(goal: str) -> str:
    """The goal's phrases that settle a slot, again as words of their own: what follows the verb
    (`zo`, the object), what follows "from" (`zf`, where it is now: not the receptacle) and what
    follows the last of to / in / on / ... (`zd`, where it goes). "Move a magazine from the bed
    to the table": the bag of words cannot tell the bed from the table."""
    words = re.findall(r"[a-z]+", goal)
    of_ends = _PHRASE_END | {"of"}
    dest = [i for i, w in enumerate(words) if w in _DESTINATION]
    roles = ["zd" + w for w in _phrase(words[dest[-1] + 1:], _PHRASE_END)] if dest else []
    for i, w in enumerate(words):
        if w == "from":
            roles += ["zf" + x for x in _phrase(words[i + 1:], of_ends)]
    roles += ["zo" + x for x in _phrase(words[1:], of_ends)]
    return " ".join(roles)


def model_text(instruction: str, steps: Sequence[str] | None = None, *, roles: bool = True) -> str:
    """What the classifier reads: the goal without politeness and its `goal_roles`, then
    (with-steps model) the step-by-step instructions and their `step_roles` (`roles=False`: the
    text alone, to tell whether it has any word the classifier knows)."""
    goal = without_courtesy(instruction.lower())
    steps = [s for s in (" ".join(s.lower().split()) for s in steps or ()) if s]
    text = goal + (" || " + goal_roles(goal) if roles else "")
    if steps:
        text += " | " + " ".join(steps) + (" || " + step_roles(steps) if roles else "")
    return text


def vectorizer(kind: str, vocabulary: dict[str, int] | None = None) -> TfidfVectorizer:
    params = dict(VECTORIZERS[kind])
    if vocabulary is not None:
        params.pop("min_df")
    return TfidfVectorizer(sublinear_tf=True, lowercase=True, dtype=np.float32, vocabulary=vocabulary, **params)


@dataclass
class SlotHead:
    classes: list[str]
    coef: np.ndarray  # (n_classes, n_features) float32
    intercept: np.ndarray  # (n_classes,)


class SlotModel:
    """Vectorizers + one linear head per slot."""

    def __init__(self, vectorizers: dict[str, TfidfVectorizer], heads: dict[str, SlotHead], meta: dict[str, Any]):
        self.vectorizers = vectorizers
        self.heads = heads
        self.meta = meta

    @property
    def with_steps(self) -> bool:
        return bool(self.meta.get("with_steps"))

    def spell(self, text: str) -> str:
        """Words the training data never had, replaced by the closest word it had ("fridg" → "fridge")."""
        known, _ = self._known_words
        return "".join(
            self._correct(w) if w.isalpha() and len(w) >= 4 and w not in known else w
            for w in re.findall(r"\w+|\W+", text)
        )

    def _correct(self, word: str) -> str:
        cache = self._corrections
        if word not in cache:
            if len(cache) > 20000:
                cache.clear()
            close = difflib.get_close_matches(word, self._known_words[1].get(word[0], ()), n=1, cutoff=0.8)
            cache[word] = close[0] if close else word
        return cache[word]

    @cached_property
    def _corrections(self) -> dict[str, str]:
        return {}

    @cached_property
    def _known_words(self) -> tuple[frozenset[str], dict[str, list[str]]]:
        words = frozenset(t for t in self.vectorizers["word"].vocabulary_ if " " not in t)
        by_initial: dict[str, list[str]] = {}
        for w in sorted(words):
            by_initial.setdefault(w[0], []).append(w)
        return words, by_initial

    def features(self, texts: Sequence[str]) -> sparse.csr_matrix:
        return sparse.hstack([self.vectorizers[k].transform(texts) for k in sorted(self.vectorizers)], format="csr")

    def scores(self, texts: Sequence[str]) -> list[dict[str, dict[str, float]]]:
        """Per text, per slot: class → decision value (higher is more likely)."""
        x = self.features(texts)
        per_slot = {s: np.asarray(x @ h.coef.T) + h.intercept for s, h in self.heads.items()}
        return [
            {s: dict(zip(self.heads[s].classes, per_slot[s][i].tolist(), strict=True)) for s in self.heads}
            for i in range(len(texts))
        ]

    # --- save / load (fitting: robogpt_planner.training.fit_template) ------------------------

    def save(self, path: str | Path) -> None:
        arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(self.meta))}
        for kind, v in self.vectorizers.items():
            terms = sorted(v.vocabulary_, key=v.vocabulary_.__getitem__)
            arrays[f"vocab_{kind}"] = np.array(terms)
            arrays[f"idf_{kind}"] = v.idf_.astype(np.float32)
        for slot, h in self.heads.items():
            arrays[f"classes_{slot}"] = np.array(h.classes)
            arrays[f"coef_{slot}"] = h.coef.astype(np.float16)
            arrays[f"intercept_{slot}"] = h.intercept.astype(np.float32)
        np.savez_compressed(path, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> SlotModel:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if meta.get("format") != FORMAT:
                raise ValueError(f"{path}: not a {FORMAT} file")
            vectorizers = {}
            for kind in VECTORIZERS:
                terms = z[f"vocab_{kind}"].tolist()
                v = vectorizer(kind, {t: i for i, t in enumerate(terms)})
                v.idf_ = z[f"idf_{kind}"].astype(np.float64)
                vectorizers[kind] = v
            heads = {
                s: SlotHead(z[f"classes_{s}"].tolist(), z[f"coef_{s}"].astype(np.float32), z[f"intercept_{s}"])
                for s in SLOTS
            }
        return cls(vectorizers, heads, meta)


def read_scores(models: Mapping[bool, SlotModel],
                items: Sequence[tuple[str, Sequence[str] | None]]) -> list[dict[str, dict[str, float]]]:
    """`SlotModel.scores` of many (goal, steps) inputs, each read by the model of its kind
    (`models[True]` where there are steps), spelling corrected; each model runs once."""
    out: list[dict[str, dict[str, float]]] = [{}] * len(items)
    for with_steps, model in models.items():
        idx = [i for i, (_, steps) in enumerate(items) if bool(steps) == with_steps]
        if idx:
            scores = model.scores([model.spell(model_text(*items[i])) for i in idx])
            for i, sc in zip(idx, scores, strict=True):
                out[i] = sc
    return out
