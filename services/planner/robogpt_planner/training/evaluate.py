"""HLP ACC evaluation of a planner backend over a JSONL file (the logic behind `robogpt plan eval`).

Each record has `instruction` (optional `prefix`, `category` or `task_type`, `low_level`) and a
reference: a canonical `plan`, or — when `plan` is absent or ALFRED's `high_pddl` — the ALFRED task
fields expanded per spec/plan.md. Records are planned one at a time, so `latency_ms` is the
per-instruction time of the backend (no HTTP).

Next to HLP ACC (a refusal counts as wrong there), precision: the share of the plans the backend
returned that are exactly right. A refusal is a 4xx ServiceError (e.g. 422 unplannable_instruction);
the refusal rate is refusals over all records. A 5xx (backend down, timeout) is a failure: neither
a returned plan nor a refusal. Both figures come overall and per task type / category.
"""

from __future__ import annotations

import random
import statistics
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.planner import PlanRequest
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.plan import HlpReport, plan_task_type, read_jsonl, record_type, reference_plan

from robogpt_planner.service import PlannerService

PERTURBATIONS = ("lower", "typos", "polite")


def perturb(text: str, kind: str, seed: int) -> str:
    """The instruction as users also write it: all lower case, with typos (one in four words of 4+
    letters gets two letters swapped or one dropped), or wrapped in politeness."""
    rng = random.Random(seed)
    if kind == "lower":
        return text.lower()
    if kind == "polite":
        body = text.strip().rstrip(".!")
        return f"Hi robot, could you please {body[:1].lower()}{body[1:]}? Thank you so much!"
    if kind == "typos":
        words = text.split()
        for i, w in enumerate(words):
            if len(w) >= 4 and w.isalpha() and rng.random() < 0.25:
                j = rng.randrange(len(w) - 1)
                words[i] = w[:j] + w[j + 1] + w[j] + w[j + 2:] if rng.random() < 0.5 else w[:j] + w[j + 1:]
        return " ".join(words)
    raise ValueError(f"unknown perturbation {kind!r}; known: {PERTURBATIONS}")


def request_for(
    record: Mapping[str, Any], *, with_steps: bool, backend: str | None, perturbation: str | None = None, seed: int = 0
) -> PlanRequest:
    steps = record.get("low_level") if with_steps else None
    instruction = perturb(record["instruction"], perturbation, seed) if perturbation else record["instruction"]
    return PlanRequest(instruction=instruction, prefix=record.get("prefix"), steps=steps or None, backend=backend)


def percentile(values: Sequence[float], q: float) -> float:
    if not values:
        return 0.0
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q / 100 * (len(ordered) - 1)))]


@dataclass
class Precision:
    """Counts behind precision and refusal rate of one group (or the whole split)."""

    n: int = 0
    returned: int = 0  # a plan came back
    correct: int = 0  # ... and it equals the reference exactly
    refused: int = 0  # a 4xx ServiceError: the backend declined the instruction
    failed: int = 0  # any other ServiceError (5xx): no answer at all

    @property
    def precision(self) -> float | None:
        """Exactly right / returned; None when nothing was returned."""
        return self.correct / self.returned if self.returned else None

    @property
    def refusal_rate(self) -> float:
        return self.refused / self.n if self.n else 0.0

    def add(self, *, returned: bool, correct: bool, refused: bool) -> None:
        self.n += 1
        self.returned += returned
        self.correct += returned and correct
        self.refused += refused
        self.failed += not returned and not refused

    def as_dict(self) -> dict[str, Any]:
        return {"precision": self.precision, "returned": self.returned, "refused": self.refused,
                "refusal_rate": self.refusal_rate, "failed": self.failed}


def is_refusal(exc: ServiceError) -> bool:
    """A 4xx: the backend read the request and declined it (a 5xx is a failure, not a refusal)."""
    return 400 <= exc.status < 500


@dataclass
class Evaluation:
    backend: str
    model: str
    report: HlpReport = field(default_factory=HlpReport)
    confusion: Counter = field(default_factory=Counter)  # (reference type, plan-shape type) -> n
    latencies_ms: list[float] = field(default_factory=list)
    errors: Counter = field(default_factory=Counter)
    precision: Precision = field(default_factory=Precision)
    precision_per_type: dict[str, Precision] = field(default_factory=dict)

    def count(self, group: str, *, returned: bool, correct: bool, refused: bool) -> None:
        for counts in (self.precision, self.precision_per_type.setdefault(group, Precision())):
            counts.add(returned=returned, correct=correct, refused=refused)

    def as_dict(self) -> dict[str, Any]:
        lat = self.latencies_ms
        out = self.report.as_dict()
        for name, per in out["per_type"].items():
            per.update(self.precision_per_type.get(name, Precision()).as_dict())
        out.update(self.precision.as_dict())
        out.update(
            backend=self.backend,
            model=self.model,
            latency_ms={
                "p50": percentile(lat, 50),
                "p90": percentile(lat, 90),
                "p99": percentile(lat, 99),
                "mean": statistics.fmean(lat) if lat else 0.0,
            },
            errors=dict(self.errors),
            confusion=[{"reference": r, "predicted": p, "n": n} for (r, p), n in sorted(self.confusion.items())],
        )
        return out


async def evaluate(
    service: PlannerService,
    records: Sequence[Mapping[str, Any]],
    *,
    backend: str | None = None,
    with_steps: bool = False,
    perturbation: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Evaluation:
    """`progress(done, total)` is called after each record (a CLI's progress bar)."""
    chosen = service.backend(backend)
    result = Evaluation(backend=chosen.name, model=chosen.model)
    for i, record in enumerate(records):
        ref = reference_plan(record)
        group = record_type(record)
        request = request_for(record, with_steps=with_steps, backend=chosen.name, perturbation=perturbation, seed=i)
        start = time.perf_counter()
        refused = False
        try:
            pred = (await service.plan(request)).plan
        except ServiceError as exc:
            pred = None
            refused = is_refusal(exc)
            result.errors[exc.code] += 1
        result.latencies_ms.append((time.perf_counter() - start) * 1000)
        correct = result.report.add(group, pred, ref)
        result.count(group, returned=pred is not None, correct=correct, refused=refused)
        result.confusion[(group, plan_task_type(pred) if pred else "error")] += 1
        if progress is not None:
            progress(i + 1, len(records))
    return result


def load_records(path: str | Path, limit: int | None = None) -> list[dict[str, Any]]:
    records = []
    for record in read_jsonl(path):
        records.append(record)
        if limit is not None and len(records) >= limit:
            break
    return records


def evaluate_match(matcher, records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Match measured on its own: each record's `subgoals` in order (one context per record) against
    the labelled `steps` (one list of "Action Type" strings per subgoal).

    Reports exact match per subgoal (all its steps right), first-step action and object accuracy,
    and the share of whole records whose every subgoal matched.
    """
    from robogpt_planner.match import Context, MatchError

    n = exact = action_ok = object_ok = unmatched = whole = 0
    for record in records:
        ctx = Context()
        all_ok = True
        for subgoal, labels in zip(record["subgoals"], record["steps"], strict=True):
            n += 1
            try:
                got = [s.text for s in matcher.match_subgoal(subgoal, ctx)]
            except MatchError:
                got = []
                unmatched += 1
            exact += got == labels
            all_ok &= got == labels
            if got and labels:
                first_action, first_object = labels[0].split(" ", 1)
                action_ok += got[0].split(" ", 1)[0] == first_action
                object_ok += got[0].split(" ", 1)[1] == first_object
        whole += all_ok
    return {
        "subgoals": n,
        "exact": exact / n if n else 0.0,
        "first_action_acc": action_ok / n if n else 0.0,
        "first_object_acc": object_ok / n if n else 0.0,
        "unmatched": unmatched,
        "records": len(records),
        "records_all_exact": whole / len(records) if records else 0.0,
    }
