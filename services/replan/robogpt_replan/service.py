"""Re-Plan's logic (no FastAPI): validate a request, pick the strategy, rewrite the plan."""

from __future__ import annotations

import time
from collections.abc import Sequence

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.replan import (
    LLMNotConfigured,
    ModelNotReady,
    Needs,
    RankedCandidate,
    ReplanBatchItem,
    ReplanBatchRequest,
    ReplanBatchResponse,
    ReplanItemError,
    ReplanRequest,
    ReplanResponse,
    ReplanStrategy,
    UnknownCandidateType,
    UnknownNeedType,
)
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.ontology import canonical_type
from robogpt_replan.backends import STRATEGIES, Decision, EmbeddingMatcher, LLMStrategy, Query
from robogpt_replan.roles import failures, merge, needs_from_plan

SLICED = "Sliced"


def rewrite_plan(plan: Sequence[PlanStep], target: str, replacement: str) -> tuple[list[PlanStep], list[int]]:
    """Every step on `target` now acts on `replacement`; so does every step on `<target>Sliced`
    when `<replacement>Sliced` is a type. Returns the new plan and the indices rewritten."""
    sliced = canonical_type(replacement + SLICED) if canonical_type(target + SLICED) else None
    swap = {target: replacement, **({target + SLICED: sliced} if sliced else {})}
    out, changed = [], []
    for i, s in enumerate(plan):
        if s.object in swap:
            out.append(PlanStep(action=s.action, object=swap[s.object]))
            changed.append(i)
        else:
            out.append(s)
    return out, changed


def most_similar_able(ranked: Sequence[tuple[str, float]], fails: dict[str, list[str]]) -> tuple[str | None, float]:
    """The first of `ranked` (best first) that fails no role check, with its similarity; (None, 0.0)."""
    return next(((t, s) for t, s in ranked if not fails[t]), (None, 0.0))


class ReplanService:
    def __init__(
        self,
        matcher: EmbeddingMatcher,
        *,
        threshold: float,
        strategy: ReplanStrategy = ReplanStrategy.EMBEDDING,
        llm: LLMStrategy | None = None,
    ) -> None:
        self.matcher = matcher
        self.threshold = threshold
        self.strategy = strategy
        self.llm = llm

    async def warmup(self) -> None:
        """Load the model and cache the ontology embeddings (the app runs this in the background)."""
        await self.matcher.embedder.run(self.matcher.warm)

    def backends(self) -> BackendListResponse:
        """Every registered strategy and the default one (a request's `strategy` may pick another)."""
        return BackendListResponse(backends=STRATEGIES.status(), active=self.strategy.value)

    def ready_check(self) -> None:
        if not self.matcher.ready:
            raise ModelNotReady("the embedding model is still loading")

    def query(self, request: ReplanRequest) -> Query:
        types: dict[str, int] = {}
        unknown: list[str] = []
        for c in request.candidates:
            name = canonical_type(c.object_type)
            if name is None:
                unknown.append(c.object_type)
            else:
                types[name] = max(types.get(name, 0), c.pixels or 0)
        if unknown:
            raise UnknownCandidateType(
                f"{len(unknown)} candidate(s) name no ontology type",
                detail={"unknown": list(dict.fromkeys(unknown))[:20]},
            )
        if request.needs is not None:
            odd = [t for t in (*request.needs.holds, *request.needs.fits_in) if canonical_type(t) is None]
            if odd:
                raise UnknownNeedType(f"{len(odd)} type(s) in needs name no ontology type", detail={"unknown": odd[:20]})
        return Query(
            target=request.target,
            target_type=canonical_type(request.target),
            candidates=tuple(types),
            threshold=self.threshold if request.threshold is None else request.threshold,
            pixels=types,
        )

    def _backend(self, strategy: ReplanStrategy) -> EmbeddingMatcher | LLMStrategy:
        if strategy is ReplanStrategy.LLM:
            if self.llm is None:
                raise LLMNotConfigured("the llm strategy needs REPLAN_LLM_BASE_URL (and REPLAN_LLM_MODEL)")
            return self.llm
        return self.matcher

    async def replan(self, request: ReplanRequest) -> ReplanResponse:
        start = time.perf_counter()
        self.ready_check()
        query = self.query(request)
        strategy = request.strategy or self.strategy
        decision: Decision = await self._backend(strategy).decide(query)
        needs = self.needs(request, query)
        fails = {t: failures(t, needs, query.target_type) for t, _ in decision.ranked}
        replacement, similarity = self.choose(strategy, decision, fails, query.threshold)
        plan, changed = None, []
        if request.plan is not None:
            plan = list(request.plan)
            if replacement and query.target_type and replacement != query.target_type:
                plan, changed = rewrite_plan(plan, query.target_type, replacement)
        return ReplanResponse(
            target=query.target,
            target_type=query.target_type,
            replacement=replacement,
            similarity=similarity,
            threshold=query.threshold,
            ranked=[RankedCandidate(object_type=t, similarity=s, fails=fails[t]) for t, s in decision.ranked],
            plan=plan,
            replaced_steps=changed,
            strategy=strategy,
            needs=needs,
            latency_ms=round((time.perf_counter() - start) * 1000, 3),
        )

    @staticmethod
    def needs(request: ReplanRequest, query: Query) -> Needs:
        """The role to check: the request's `needs` and what its plan asks of the target."""
        derived = needs_from_plan(request.plan, query.target_type) if request.plan and query.target_type else None
        return merge(request.needs, derived)

    @staticmethod
    def choose(strategy: ReplanStrategy, decision: Decision, fails: dict[str, list[str]],
               threshold: float) -> tuple[str | None, float]:
        """Affordance before similarity: the embedding strategy takes the most similar candidate
        that can play the role, if it reaches the threshold; the llm strategy's choice stands only
        if it can play the role."""
        if strategy is ReplanStrategy.LLM:
            ok = decision.replacement is not None and not fails.get(decision.replacement)
            return (decision.replacement if ok else None), decision.similarity
        best, score = most_similar_able(decision.ranked, fails)
        return (best if best is not None and score >= threshold else None), score

    async def replan_batch(self, request: ReplanBatchRequest) -> ReplanBatchResponse:
        start = time.perf_counter()
        self.ready_check()
        results = []
        for item in request.items:
            try:
                results.append(ReplanBatchItem(result=await self.replan(item)))
            except ServiceError as exc:
                results.append(ReplanBatchItem(error=ReplanItemError(code=exc.code, message=exc.message, status=exc.status)))
        return ReplanBatchResponse(results=results, latency_ms=round((time.perf_counter() - start) * 1000, 3))

    async def aclose(self) -> None:
        if self.llm is not None:
            await self.llm.aclose()
        self.matcher.embedder.close()
