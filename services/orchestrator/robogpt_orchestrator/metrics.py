"""ALFRED's episode metrics, computed as ALFRED's code does (models/eval/eval_task.py).

Per episode: s (success), gc = completed / total goal conditions, and with the expert's path length
L* and the agent's step count t: s_spl = s * min(1, L*/t), pc_spl = gc * min(1, L*/t).
Aggregated: SR = mean(s); GC = sum(completed) / sum(total) (a micro-average);
PLWSR = sum(s_spl * L*) / sum(L*); PLWGC = sum(pc_spl * L*) / sum(L*); HLP ACC = mean(plan correct).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from robogpt_shared.contracts.episode import EpisodeMetrics


def _length_weight(m: EpisodeMetrics) -> float:
    if not m.expert_steps:
        return 0.0
    return min(1.0, m.expert_steps / max(m.steps, 1))


@dataclass(frozen=True)
class Aggregate:
    n: int
    sr: float
    gc: float
    plwsr: float
    plwgc: float
    hlp_acc: float | None
    mean_steps: float

    def as_dict(self) -> dict[str, float | int | None]:
        return {"sr": self.sr, "gc": self.gc, "plwsr": self.plwsr, "plwgc": self.plwgc,
                "hlp_acc": self.hlp_acc, "n": self.n, "mean_steps": self.mean_steps}


def aggregate(episodes: Iterable[EpisodeMetrics]) -> Aggregate:
    items = list(episodes)
    if not items:
        return Aggregate(0, 0.0, 0.0, 0.0, 0.0, None, 0.0)
    completed = sum(m.goal_conditions_met for m in items)
    total = sum(m.goal_conditions_total for m in items)
    weights = sum(m.expert_steps or 0 for m in items)
    plw_s = sum((1.0 if m.success else 0.0) * _length_weight(m) * (m.expert_steps or 0) for m in items)
    plw_gc = sum(_gc(m) * _length_weight(m) * (m.expert_steps or 0) for m in items)
    judged = [m.hlp_correct for m in items if m.hlp_correct is not None]
    return Aggregate(
        n=len(items),
        sr=sum(m.success for m in items) / len(items),
        gc=completed / total if total else 0.0,
        plwsr=plw_s / weights if weights else 0.0,
        plwgc=plw_gc / weights if weights else 0.0,
        hlp_acc=sum(judged) / len(judged) if judged else None,
        mean_steps=sum(m.steps for m in items) / len(items),
    )


def _gc(m: EpisodeMetrics) -> float:
    if m.success:
        return 1.0  # ALFRED: a successful episode has gc = 1
    return m.goal_conditions_met / m.goal_conditions_total if m.goal_conditions_total else 0.0
