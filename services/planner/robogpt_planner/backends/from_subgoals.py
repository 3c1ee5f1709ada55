"""What the LLM backends share: a model's answer → subgoals → canonical steps (via Match).

An answer with no readable subgoals, or with a "subgoal" that holds no action, is the model's fault
(502 `invalid_model_output`); subgoals whose object is no ALFRED type (an object ALFRED never had)
make the instruction unplannable (422 `unplannable_instruction`, the subgoal in the detail).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable

from robogpt_shared.contracts.planner import InvalidModelOutput, UnplannableInstruction

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.match import Matcher, MatchError
from robogpt_planner.prompt import parse_subgoals
from robogpt_planner.settings import PlannerSettings

MAX_ANSWER_CHARS = 400


def matcher(settings: PlannerSettings) -> tuple[Matcher, Callable[[], None] | None]:
    """The Match stage the LLM backends share, and the call that loads its embeddings (if enabled
    and sentence-transformers is installed: an optional part, without it Match uses the lexicon)."""
    if settings.match_embeddings and importlib.util.find_spec("sentence_transformers"):
        from robogpt_planner.embed import TypeEmbedder

        embedder = TypeEmbedder()
        return Matcher(embedder, settings.match_min_similarity), embedder.load
    return Matcher(None, settings.match_min_similarity), None


def plan_from_answer(answer: str, matcher: Matcher) -> BackendPlan:
    subgoals = parse_subgoals(answer)
    if not subgoals:
        raise InvalidModelOutput(
            "the model answered no subgoals", detail={"answer": answer[:MAX_ANSWER_CHARS]}
        )
    try:
        steps = matcher.match(subgoals)
    except MatchError as exc:
        if not exc.unknown_object:
            raise InvalidModelOutput(
                f"the model's subgoal {exc.subgoal!r} is no action", detail={"subgoals": subgoals}
            ) from exc
        raise UnplannableInstruction(
            f"subgoal {exc.subgoal!r} maps to no valid step ({exc.reason})",
            detail={"subgoal": exc.subgoal, "subgoals": subgoals},
        ) from exc
    if not steps:
        raise InvalidModelOutput("the model's subgoals contain no step", detail={"subgoals": subgoals})
    return BackendPlan(steps=steps, subgoals=subgoals)
