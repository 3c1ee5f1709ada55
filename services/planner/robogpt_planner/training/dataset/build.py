"""`robogpt data build`: the planning dataset, as JSONL that HF `datasets` loads, plus its card.

Sources: every ALFRED train instruction with its canonical plan, goal-only and goal + step-by-step;
noisy rewrites of ALFRED goals (typos, lower case, politeness); templated examples of the new
categories over real scene contents; optionally self-instructed pairs from an LLM endpoint. Every
example is checked by the symbolic validator and dropped (and counted) when it fails.
"""

from __future__ import annotations

import json
import random
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, fields
from pathlib import Path

from robogpt_shared.plan import Goal, PlanError, expand, expand_all, goal_from_record, read_jsonl

from robogpt_planner.model.program import canonical_goal
from robogpt_planner.plan_validator import achieves, validate
from robogpt_planner.training.dataset import noise, templates

DEFAULT_COUNTS = {"quantity": 5000, "hidden": 5000, "prefix": 6000, "compound": 7000, "long": 4000,
                  "ontology": 4000, "robust": 4000}
TEMPLATE_NOISE = 0.12
GOAL_FIELDS = [f.name for f in fields(Goal)]


def goal_row(goal: Goal) -> dict:
    """A goal as a JSON object with every field present (a fixed schema for Arrow)."""
    row = {name: getattr(goal, name) for name in GOAL_FIELDS}
    row["task_type"] = goal.task_type.value
    return row


def example(id_: str, category: str, source: str, instruction: str, steps: list[str], goals: list[Goal],
            noise_kind: str | None = None) -> dict:
    goals = [canonical_goal(g) for g in goals]
    return {
        "id": id_, "category": category, "source": source, "instruction": instruction, "steps": steps,
        "program": [goal_row(g) for g in goals], "plan": [s.text for s in expand_all(goals)], "noise": noise_kind,
    }


def check(goals: list[Goal]) -> str | None:
    """Why the plan of these goals is invalid or misses a goal, or None."""
    try:
        plan = expand_all(goals)
    except PlanError as exc:
        return f"expansion: {exc}"
    violation = validate(plan)
    if violation is not None:
        return str(violation)
    for g in goals:
        miss = achieves(expand(g), g)
        if miss is not None:
            return miss
    return None


@dataclass
class BuildReport:
    counts: Counter = field(default_factory=Counter)
    sources: Counter = field(default_factory=Counter)
    candidates: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    reasons: Counter = field(default_factory=Counter)

    def keep(self, row: dict, goals: list[Goal]) -> bool:
        self.candidates[row["category"]] += 1
        reason = check(goals)
        if reason is not None:
            self.rejected[row["category"]] += 1
            self.reasons[reason.split(":")[-1].strip()[:60]] += 1
            return False
        self.counts[row["category"]] += 1
        self.sources[row["source"]] += 1
        return True

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    @property
    def rejection_rate(self) -> float:
        n = sum(self.candidates.values())
        return sum(self.rejected.values()) / n if n else 0.0


def alfred_examples(records: Iterable[dict], rng: random.Random, n_robust: int) -> Iterator[tuple[dict, list[Goal]]]:
    """Goal-only and goal + steps for every record, then `n_robust` noisy rewrites of goals."""
    pool = []
    for r in records:
        try:
            goal = goal_from_record(r)
        except PlanError:
            continue
        pool.append((r, goal))
        yield example(f"{r['id']}/goal", r["task_type"], "alfred", r["instruction"], [], [goal]), [goal]
        yield example(f"{r['id']}/steps", r["task_type"], "alfred", r["instruction"], list(r["low_level"]), [goal]), [goal]
    for i in range(n_robust):
        r, goal = rng.choice(pool)
        text, kind = noise.noisy(r["instruction"], rng)
        yield example(f"robust/{i}", "robust", "alfred+noise", text, [], [goal], kind), [goal]


def templated_examples(counts: dict[str, int], rng: random.Random,
                       alfred_goals: list[tuple[str, Goal]]) -> Iterator[tuple[dict, list[Goal]]]:
    scenes = templates.Scenes()
    for category in templates.CATEGORIES:
        gen = templates.GENERATORS[category]
        for i in range(counts.get(category, 0)):
            if category == "compound":
                text, goals = gen(scenes, rng, alfred_goals)
            else:
                text, goals = gen(scenes, rng)
            kind = None
            if rng.random() < TEMPLATE_NOISE:
                text, kind = noise.noisy(text, rng)
            yield example(f"{category}/{i}", category, "template", text, [], goals, kind), goals


def build(alfred_train: str | Path, out_dir: str | Path, *, seed: int = 0, counts: dict[str, int] | None = None,
          extra: Iterable[tuple[dict, list[Goal]]] = (), limit_alfred: int | None = None, progress=None) -> BuildReport:
    """Write `planning.jsonl` (+ `report.json`) into `out_dir`; returns the counts."""
    counts = {**DEFAULT_COUNTS, **(counts or {})}
    rng = random.Random(seed)
    records = list(read_jsonl(alfred_train))[:limit_alfred]
    alfred_goals = []
    for r in records:
        try:
            alfred_goals.append((r["instruction"], goal_from_record(r)))
        except PlanError:
            pass
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = BuildReport()
    streams = [alfred_examples(records, rng, counts["robust"]), templated_examples(counts, rng, alfred_goals), extra]
    with (out / "planning.jsonl").open("w", encoding="utf-8") as fh:
        for stream in streams:
            for row, goals in stream:
                if report.keep(row, goals):
                    fh.write(json.dumps(row) + "\n")
                if progress is not None:
                    progress(1)
    (out / "report.json").write_text(json.dumps(report_dict(report, seed), indent=1))
    return report


def report_dict(report: BuildReport, seed: int) -> dict:
    return {
        "seed": seed, "total": report.total, "counts": dict(report.counts), "sources": dict(report.sources),
        "candidates": dict(report.candidates), "rejected": dict(report.rejected),
        "rejection_rate": report.rejection_rate, "top_rejection_reasons": dict(report.reasons.most_common(10)),
    }
