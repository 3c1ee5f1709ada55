"""HLP ACC and step accuracy (spec/plan.md).

HLP ACC: the share of instructions whose predicted plan equals the reference exactly (same
length, same action and object at every position). Step accuracy: 1 - Levenshtein(pred, ref) /
len(ref) over steps, averaged; as the spec writes it, it is not clipped, so a prediction much
longer than the reference scores below zero. It never replaces HLP ACC.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from robogpt_shared.contracts.plan import PlanStep

Key = tuple[str, str]


def _keys(plan: Sequence[PlanStep]) -> list[Key]:
    return [(s.action.value, s.object) for s in plan]


def plans_equal(pred: Sequence[PlanStep], ref: Sequence[PlanStep]) -> bool:
    return _keys(pred) == _keys(ref)


def step_distance(pred: Sequence[PlanStep], ref: Sequence[PlanStep]) -> int:
    """Levenshtein distance with steps as symbols (insert, delete, substitute cost 1)."""
    a, b = _keys(pred), _keys(ref)
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i]
        for j, y in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


def step_accuracy(pred: Sequence[PlanStep], ref: Sequence[PlanStep]) -> float:
    if not ref:
        return 1.0 if not pred else 0.0
    return 1.0 - step_distance(pred, ref) / len(ref)


@dataclass
class Score:
    """Counts behind one figure."""

    n: int = 0
    correct: int = 0
    step_acc_sum: float = 0.0

    @property
    def hlp_acc(self) -> float:
        return self.correct / self.n if self.n else 0.0

    @property
    def step_acc(self) -> float:
        return self.step_acc_sum / self.n if self.n else 0.0

    def add(self, pred: Sequence[PlanStep] | None, ref: Sequence[PlanStep]) -> bool:
        """Count one instruction; a missing prediction (the planner failed) is wrong with step acc 0."""
        self.n += 1
        if pred is None:
            return False
        ok = plans_equal(pred, ref)
        self.correct += ok
        self.step_acc_sum += step_accuracy(pred, ref)
        return ok

    def as_dict(self) -> dict[str, float | int]:
        return {"hlp_acc": self.hlp_acc, "n": self.n, "correct": self.correct, "step_acc": self.step_acc}


@dataclass
class HlpReport:
    """HLP ACC and step accuracy over a split and per group (task type or category)."""

    overall: Score = field(default_factory=Score)
    per_type: dict[str, Score] = field(default_factory=dict)

    def add(self, group: str, pred: Sequence[PlanStep] | None, ref: Sequence[PlanStep]) -> bool:
        self.per_type.setdefault(group, Score()).add(pred, ref)
        return self.overall.add(pred, ref)

    def as_dict(self) -> dict:
        return {
            "hlp_acc": self.overall.hlp_acc,
            "n": self.overall.n,
            "correct": self.overall.correct,
            "step_acc": self.overall.step_acc,
            "per_type": {k: v.as_dict() for k, v in sorted(self.per_type.items())},
        }


def score(items: Iterable[tuple[str, Sequence[PlanStep] | None, Sequence[PlanStep]]]) -> HlpReport:
    """An `HlpReport` from (group, predicted plan or None, reference plan) triples."""
    report = HlpReport()
    for group, pred, ref in items:
        report.add(group, pred, ref)
    return report
