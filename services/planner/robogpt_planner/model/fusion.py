"""What the decoder's first goal is fused with: the slot reader's reading and the template
classifiers' (TF-IDF + linear SVM, `slots.py`), as log-probabilities in the decoder's slot spaces.

prior = reader_share x reader + (1 - reader_share) x template (log-linear, per slot), then the
first position's slot distributions become (1 - alpha) x decoder + alpha x prior, renormalised
(`constrained_decode.fuse`). The template's decision values are turned into log-probabilities by a
softmax at `template_beta`. Each input kind (goal-only, goal + steps) has its own `Fusion`,
measured on ALFRED valid_seen and generalization_dev (docs/planner_model.md).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from functools import cache

import numpy as np
from robogpt_planner.model.program import MRECEPS, TASKS, TOGGLES, vocab
from robogpt_planner.model.reader import READER_SLOTS
from robogpt_planner.slots import NONE


@dataclass(frozen=True)
class Fusion:
    alpha: float                # the prior's weight against the decoder at the first goal (0 = decoder only)
    reader_share: float = 1.0   # the reader's weight within the prior; the rest is the template's
    template_beta: float = 3.0  # SVM decision value x beta -> logit

    def __post_init__(self) -> None:
        if not (0.0 <= self.alpha <= 1.0 and 0.0 <= self.reader_share <= 1.0 and self.template_beta > 0):
            raise ValueError(f"fusion weights out of range: {self}")

    @property
    def needs_template(self) -> bool:
        return self.alpha > 0 and self.reader_share < 1.0

    def as_dict(self) -> dict:
        return asdict(self)


@cache
def _spaces() -> dict[str, tuple[str, tuple[str, ...]]]:
    """Reader slot -> (the template's slot name, the template class name of each decoder index)."""
    types = vocab().types
    return {"task": ("task_type", TASKS), "object": ("object", types), "sliced": ("sliced", ("False", "True")),
            "parent": ("parent", types), "mrecep": ("mrecep", MRECEPS), "toggle": ("toggle", TOGGLES)}


_FILLED = {"look_at_obj_in_light": ("toggle",), "pick_and_place_with_movable_recep": ("parent", "mrecep")}


def _task_values(scores: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """Each task's decision value plus, as in the template's own decode (`template_decode.py`), the
    template's word on the slots the task fills or leaves empty: the best real value of a slot it
    fills (the lamp, the movable receptacle), the "None" value of one it leaves empty. The decoder's
    slot spaces have no "None", so without this "no movable receptacle" would count for nothing."""
    out = {}
    for task, value in scores["task_type"].items():
        filled = _FILLED.get(task, ("parent",))
        for slot in ("parent", "mrecep", "toggle"):
            if slot in filled:
                value += max((v for c, v in scores[slot].items() if c != NONE), default=0.0)
            else:
                value += scores[slot].get(NONE, 0.0)
        out[task] = value
    return out


def template_prior(scores: Mapping[str, Mapping[str, float]], beta: float) -> dict[str, np.ndarray]:
    """The template's per-slot decision values as log-probabilities over the decoder's slot values
    (the task's with `_task_values`). A value the template never saw in ALFRED (a pre-sliced type,
    an object ALFRED lacks) is NaN: no opinion, so the decoder's score of it stands
    (`constrained_decode.fuse`)."""
    out = {}
    for slot, (name, classes) in _spaces().items():
        values = _task_values(scores) if name == "task_type" else scores[name]
        logits = np.array([values.get(c, np.nan) for c in classes], dtype=np.float64) * beta
        known = ~np.isnan(logits)
        out[slot] = logits - np.logaddexp.reduce(logits[known])
    return out


def mix(reader: Mapping[str, np.ndarray] | None, template: Mapping[str, np.ndarray] | None,
        fusion: Fusion) -> dict[str, np.ndarray] | None:
    """The prior of one input from whichever readings there are."""
    if reader is None and template is None:
        return None
    if template is None:
        return dict(reader)
    if reader is None:
        return dict(template)
    w = fusion.reader_share
    return {s: np.where(np.isnan(template[s]), reader[s], w * reader[s] + (1.0 - w) * template[s])
            for s in READER_SLOTS}


class TemplateReading:
    """The template backend's two classifiers, read as the robo model's prior (same text rules:
    politeness stripped, spelling corrected; the with-steps model where there are steps)."""

    def __init__(self, goal_model, steps_model) -> None:
        from robogpt_planner.slots import SlotModel

        self.models = {False: SlotModel.load(goal_model), True: SlotModel.load(steps_model)}

    def scores(self, text: str, steps: Sequence[str] | None) -> dict[str, dict[str, float]]:
        return self.scores_batch([(text, steps)])[0]

    def scores_batch(self, items: Sequence[tuple[str, Sequence[str] | None]]) -> list[dict[str, dict[str, float]]]:
        """`scores` of many (text, steps) inputs, each classifier run once over its inputs."""
        from robogpt_planner.slots import read_scores

        return read_scores(self.models, items)
