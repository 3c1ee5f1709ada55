"""What the LLM backends share: a model's answer → subgoals → canonical steps (via Match).

An answer with no readable subgoals, or with a "subgoal" that holds no action, is the model's fault
(502 `invalid_model_output`); subgoals whose object is no ALFRED type (an object ALFRED never had)
make the instruction unplannable (422 `unplannable_instruction`, the subgoal in the detail).
"""

from __future__ import annotations

from robogpt_shared.contracts.planner import InvalidModelOutput, UnplannableInstruction

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.match import Matcher, MatchError
from robogpt_planner.prompt import parse_subgoals

MAX_ANSWER_CHARS = 400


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
