"""`template`: a Prompter/FILM-style baseline, the "w/o RoboPlanner" ablation.

Classify the ALFRED task type and its argument slots from the text (TF-IDF + linear SVMs fitted on
ALFRED train, `slots.py`), decode the best consistent combination (`template_decode.py`), apply the
count / already-sliced / environment rules, and expand the template (spec/plan.md). A request
with `steps` uses the model fitted on goal + step-by-step text. Every plan it returns is valid by
construction (known types, receptacles that accept the object).
"""

from __future__ import annotations

import asyncio
from collections.abc import Sequence
from pathlib import Path

from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest, UnplannableInstruction
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.plan import Goal, PlanError, expand

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.settings import PlannerSettings
from robogpt_planner.slots import SlotModel, model_text, read_scores
from robogpt_planner.subgoal_text import subgoals
from robogpt_planner.template_decode import apply_text_rules, decode_goal


class TemplateBackend:
    name = "template"

    def __init__(self, goal_model: Path, steps_model: Path) -> None:
        self._paths = {False: Path(goal_model), True: Path(steps_model)}
        self._models: dict[bool, SlotModel] = {}
        self._error: str | None = None
        self.model = "template-tfidf-svm"

    async def warmup(self) -> None:
        try:
            self._models = await asyncio.to_thread(self._load)
        except (OSError, ValueError, KeyError) as exc:
            self._error = f"template parameters not loadable: {exc}"
            raise BackendUnavailable(self._error) from exc
        self.model = f"template-tfidf-svm@{self._models[False].meta['train_fingerprint']}"

    def _load(self) -> dict[bool, SlotModel]:
        return {with_steps: SlotModel.load(path) for with_steps, path in self._paths.items()}

    def is_ready(self) -> bool:
        return bool(self._models)

    def not_ready_reason(self) -> str | None:
        return None if self._models else (self._error or "loading the template classifiers")

    def goals(self, requests: Sequence[PlanRequest]) -> list[Goal]:
        """The decoded goal of each request (exposed for evaluation: task-type confusion)."""
        if not self._models:
            raise BackendUnavailable(self.not_ready_reason() or "not ready")
        scores = read_scores(self._models, [(r.instruction, r.steps) for r in requests])
        return [apply_text_rules(decode_goal(sc), r.instruction, r.prefix)
                for r, sc in zip(requests, scores, strict=True)]

    def _known_words(self, request: PlanRequest) -> bool:
        model = self._models[bool(request.steps)]
        return model.features([model_text(request.instruction, request.steps, roles=False)]).nnz > 0

    async def plan(self, request: PlanRequest) -> BackendPlan:
        result = (await self.plan_batch([request]))[0]
        if isinstance(result, ServiceError):
            raise result
        return result

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        goals = self.goals(requests)
        out: list[BackendPlan | ServiceError] = []
        for request, goal in zip(requests, goals, strict=True):
            if not self._known_words(request):
                out.append(UnplannableInstruction("the instruction has no word the template planner knows"))
                continue
            try:
                steps = expand(goal)
            except PlanError as exc:
                out.append(UnplannableInstruction(f"no valid plan: {exc}"))
                continue
            out.append(BackendPlan(steps=steps, subgoals=subgoals(steps)))
        return out


def create(settings: PlannerSettings) -> TemplateBackend:
    """The registry's factory (robogpt_planner.registry)."""
    return TemplateBackend(settings.template_goal_model, settings.template_steps_model)
