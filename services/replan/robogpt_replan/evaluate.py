"""Scoring Re-Plan on JSONL cases `{target, inventory, expected, acceptable}` (data/replan/*.jsonl).

A case is right when the service substitutes `expected` (or one of `acceptable`), or abstains when
`expected` is null. Precision is over the cases where it substituted; abstention recall is over the
cases whose `expected` is null. `sweep` ranks each case once and scores every threshold.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from robogpt_shared.contracts.replan import Candidate, Needs, ReplanRequest, ReplanStrategy
from robogpt_replan.backends import Query
from robogpt_replan.embedder import SentenceEmbedder
from robogpt_replan.lexicon import split_name
from robogpt_replan.roles import failures
from robogpt_replan.service import ReplanService, most_similar_able


class ReplanCase(BaseModel):
    model_config = ConfigDict(extra="ignore")  # id, room, kind, notes are documentation

    target: str = Field(min_length=1)
    inventory: list[str]
    expected: str | None
    acceptable: list[str] = Field(default_factory=list)
    needs: Needs | None = None
    kind: str | None = None
    id: str | None = None

    def right(self, replacement: str | None) -> bool:
        if self.expected is None:
            return replacement is None
        return replacement == self.expected or (replacement is not None and replacement in self.acceptable)


class CaseFileError(ValueError):
    pass


def load_cases(path: Path) -> list[ReplanCase]:
    cases = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            cases.append(ReplanCase.model_validate_json(line))
        except ValidationError as exc:
            raise CaseFileError(f"{path}:{n}: not a Re-Plan case: {exc.errors(include_url=False)[0]['msg']}") from exc
    if not cases:
        raise CaseFileError(f"{path}: no cases")
    return cases


@dataclass(frozen=True)
class Score:
    n: int
    accuracy: float
    precision: float | None  # None when it never substituted
    abstain_recall: float | None  # None when no case expects an abstention
    substitutions: int

    def as_json(self) -> dict[str, float | int | None]:
        return {"accuracy": self.accuracy, "n": self.n, "precision": self.precision, "abstain_recall": self.abstain_recall}


def score(cases: Sequence[ReplanCase], predictions: Sequence[str | None]) -> Score:
    right = [c.right(p) for c, p in zip(cases, predictions, strict=True)]
    subs = [r for r, p in zip(right, predictions, strict=True) if p is not None]
    abstain = [p is None for c, p in zip(cases, predictions, strict=True) if c.expected is None]
    return Score(
        n=len(cases),
        accuracy=round(sum(right) / len(cases), 4),
        precision=round(sum(subs) / len(subs), 4) if subs else None,
        abstain_recall=round(sum(abstain) / len(abstain), 4) if abstain else None,
        substitutions=len(subs),
    )


def request_for(case: ReplanCase, threshold: float | None = None, strategy: ReplanStrategy | None = None) -> ReplanRequest:
    return ReplanRequest(
        target=case.target,
        candidates=[Candidate(object_type=t) for t in case.inventory],
        threshold=threshold,
        strategy=strategy,
        needs=case.needs,
    )


async def predict(
    service: ReplanService, cases: Iterable[ReplanCase], *, threshold: float | None = None,
    strategy: ReplanStrategy | None = None, progress: Callable[[int, int], None] | None = None,
) -> list[tuple[str | None, float]]:
    """`progress(done, total)` is called after each case (a CLI's progress bar)."""
    cases = list(cases)
    out = []
    for case in cases:
        r = await service.replan(request_for(case, threshold, strategy))
        out.append((r.replacement, r.similarity))
        if progress is not None:
            progress(len(out), len(cases))
    return out


Ranker = Callable[[Query], list[tuple[str, float]]]


def raw_name_ranker(embedder: SentenceEmbedder, *, split: bool) -> Ranker:
    """The baselines the lexicon replaces: cosine of the bare names, as written or split into words."""

    def rank(query: Query) -> list[tuple[str, float]]:
        def text(s: str) -> str:
            return split_name(s) if split else s

        vecs = embedder.encode([text(query.target), *(text(c) for c in query.candidates)])
        sims = vecs[1:] @ vecs[0]
        return sorted(((c, round(float(s), 4)) for c, s in zip(query.candidates, sims, strict=True)),
                      key=lambda t: (-t[1], t[0]))

    return rank


def sweep(
    service: ReplanService, cases: Sequence[ReplanCase], thresholds: Sequence[float], ranker: Ranker | None = None
) -> list[tuple[float, Score]]:
    """Scores at every threshold, ranking each case once (`ranker` default: the service's matcher)."""
    best = best_able(service, cases, ranker)
    return [(t, score(cases, [c if s >= t else None for c, s in best])) for t in thresholds]


def best_able(service: ReplanService, cases: Sequence[ReplanCase], ranker: Ranker | None = None
              ) -> list[tuple[str | None, float]]:
    """Each case's most similar candidate that can play the role, with its similarity (ranked once)."""
    rank = ranker or service.matcher.rank
    out = []
    for case in cases:
        request = request_for(case)
        query = service.query(request)
        ranked = rank(query)
        needs = service.needs(request, query)
        out.append(most_similar_able(ranked, {t: failures(t, needs, query.target_type) for t, _ in ranked}))
    return out




GRID = tuple(round(0.5 + 0.01 * i, 2) for i in range(51))
MIN_PRECISION = 0.97  # a wrong substitute costs more than an abstention: the floor


def pick_threshold(cases: Sequence[ReplanCase], best: Sequence[tuple[str | None, float]],
                   grid: Sequence[float] = GRID) -> float:
    """The threshold of best accuracy on `cases` among those whose substitutions are at least
    MIN_PRECISION right (none: the most precise); ties go to the highest threshold."""
    scores = [(score(cases, [c if s >= t else None for c, s in best]), t) for t in grid]
    precise = [(sc.accuracy, t) for sc, t in scores if (sc.precision or 0.0) >= MIN_PRECISION]
    return max(precise)[1] if precise else max(((sc.precision or 0.0), t) for sc, t in scores)[1]


def cross_validate(service: ReplanService, cases: Sequence[ReplanCase], folds: int = 5
                   ) -> dict[str, object]:
    """k-fold calibration of the threshold: each fold is scored at the threshold picked on the
    others (case i is in fold i % k, so each kind is spread over the folds). Returns the pooled
    held-out score, each fold's threshold and score, and the threshold picked on all the cases."""
    best = best_able(service, cases)
    predictions: list[str | None] = [None] * len(cases)
    chosen = []
    per_fold = []
    for k in range(folds):
        train = [i for i in range(len(cases)) if i % folds != k]
        t = pick_threshold([cases[i] for i in train], [best[i] for i in train])
        chosen.append(t)
        fold = list(range(k, len(cases), folds))
        for i in fold:
            c, s = best[i]
            predictions[i] = c if s >= t else None
        per_fold.append(score([cases[i] for i in fold], [predictions[i] for i in fold]).as_json())
    held_out = score(cases, predictions)
    kinds: dict[str, list[int]] = {}
    for i, case in enumerate(cases):
        kinds.setdefault(case.kind or "-", []).append(i)
    by_kind = {kind: score([cases[i] for i in idx], [predictions[i] for i in idx]).accuracy for kind, idx in kinds.items()}
    return {"held_out": held_out.as_json(), "fold_thresholds": chosen, "folds": per_fold, "by_kind": by_kind,
            "threshold": pick_threshold(cases, best)}
