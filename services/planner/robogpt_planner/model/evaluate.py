"""HLP ACC of the trained planner on an evaluation file (robogpt_shared.plan.score, spec/plan.md).

An evaluation record is an ALFRED record (parameters + high_pddl; data/alfred/*.jsonl.zst) or a
record with a canonical `plan` (generalization_dev.jsonl). `with_steps` adds the record's
step-by-step instructions (`low_level`) to the input.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from dataclasses import dataclass

from robogpt_shared.plan import HlpReport, read_jsonl, record_type, reference_plan
from robogpt_planner.model.decode import NoValidPlan
from robogpt_planner.model.predictor import RoboModel


@dataclass
class EvalResult:
    report: HlpReport
    latency_p50_ms: float
    latency_p95_ms: float
    failures: int
    errors: list[dict]

    def as_dict(self) -> dict:
        return {**self.report.as_dict(), "latency_p50_ms": self.latency_p50_ms,
                "latency_p95_ms": self.latency_p95_ms, "no_valid_plan": self.failures}


def evaluate(model: RoboModel, records: Iterable[dict], *, with_steps: bool = False, keep_errors: int = 50) -> EvalResult:
    report = HlpReport()
    times, failures, errors = [], 0, []
    for r in records:
        ref = reference_plan(r)
        steps = r.get("low_level") if with_steps else None
        try:
            pred = model.predict(r["instruction"], steps)
            plan, took = pred.steps, pred.seconds
        except NoValidPlan:
            plan, took = None, 0.0
            failures += 1
        if took:
            times.append(took * 1000)
        ok = report.add(record_type(r), plan, ref)
        if not ok and len(errors) < keep_errors:
            errors.append({"id": r.get("id"), "instruction": r["instruction"],
                           "predicted": [s.text for s in plan] if plan else None, "reference": [s.text for s in ref]})
    q = statistics.quantiles(times, n=20) if len(times) >= 2 else [0.0] * 19
    return EvalResult(report, statistics.median(times) if times else 0.0, q[18], failures, errors)


def load_records(path: str) -> list[dict]:
    return list(read_jsonl(path))
