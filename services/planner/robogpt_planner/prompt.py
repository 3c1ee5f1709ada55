"""The prompt format of the LLM backends (`hf`, `openai`) and the parser of what they answer.

A model is asked for the free-text subgoals S_n of the instruction ("find a apple", "pick up the
apple", ...); the Match stage maps them to canonical steps. Canonical text steps ("Navigate Apple")
are accepted too, since Match reads them as well.

Plain-text format (the `hf` backend; what a RoboPlanner fine-tune is trained on):

    ### Environment:                      (only with a prefix)
    There is a stove and no microwave.
    ### Instruction:
    Put a warm apple in the sink.
    ### Steps:                            (only with step-by-step instructions)
    - Go to the counter.
    ...
    ### Plan:
    find a apple
    pick up the apple
    ...

one subgoal per line, ending with an empty line or end of text. The chat format (`openai`) sends
the same content as a system message with worked examples, and asks for JSON `{"subgoals": [...]}`
(constrained by a JSON schema where the server supports it).
"""

from __future__ import annotations

import json
import re
from functools import cache
from importlib import resources
from typing import Any

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import PlanRequest

from robogpt_planner.subgoal_text import subgoals as render_subgoals

SYSTEM = (
    "You are RoboPlanner, the task planner of a household robot in AI2-THOR / ALFRED rooms. "
    "Break the user's instruction into short subgoals, one action each, in order: "
    "'find a X', 'pick up the X', 'put the X in the Y', 'open the X', 'close the X', "
    "'turn on the X', 'turn off the X', 'slice the X'. Use ALFRED object names (fridge, sink basin, "
    "counter top, dining table, desk lamp, ...). Open a fridge, microwave, cabinet, drawer, safe or box "
    "before putting something in it and close it after. Heat in the microwave, cool in the fridge, "
    "clean in the sink basin with the faucet, slice with a knife. Answer JSON: {\"subgoals\": [...]}."
)

SUBGOALS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "subgoals": {"type": "array", "items": {"type": "string", "maxLength": 200}, "minItems": 1,
                     "maxItems": 80}
    },
    "required": ["subgoals"],
    "additionalProperties": False,
}


def text_prompt(request: PlanRequest) -> str:
    """The plain-text prompt, up to and including the `### Plan:` line."""
    parts = []
    if request.prefix:
        parts.append(f"### Environment:\n{request.prefix.strip()}")
    parts.append(f"### Instruction:\n{request.instruction.strip()}")
    if request.steps:
        parts.append("### Steps:\n" + "\n".join(f"- {s.strip()}" for s in request.steps))
    parts.append("### Plan:\n")
    return "\n".join(parts)


def text_target(plan: list[PlanStep]) -> str:
    """What a model trained on this format should write after `text_prompt` for `plan`."""
    return "\n".join(render_subgoals(plan)) + "\n\n"


@cache
def _examples() -> list[dict[str, Any]]:
    raw = resources.files("robogpt_planner").joinpath("data", "prompt_examples.jsonl").read_text()
    return [json.loads(line) for line in raw.splitlines() if line.strip()]


def chat_messages(request: PlanRequest, n_examples: int = 3) -> list[dict[str, str]]:
    """System message, worked examples (user → assistant JSON), then the request."""
    messages = [{"role": "system", "content": SYSTEM}]
    for ex in _examples()[:n_examples]:
        plan = [PlanStep.model_validate(s) for s in ex["plan"]]
        messages.append({"role": "user", "content": text_prompt(PlanRequest(instruction=ex["instruction"]))})
        messages.append({"role": "assistant", "content": json.dumps({"subgoals": render_subgoals(plan)})})
    messages.append({"role": "user", "content": text_prompt(request)})
    return messages


_NUMBERED = re.compile(r"^\s*(?:[-*•]|\d+[.)]|step \d+:)\s*", re.IGNORECASE)


def parse_subgoals(text: str) -> list[str]:
    """Subgoals from a model's answer: JSON `{"subgoals": [...]}` or a JSON list, else one per line
    (bullets and numbers stripped), stopping at the first blank line after some subgoals or at a
    new `###` section. Empty list when nothing usable is there."""
    text = text.strip()
    candidate = text[text.find("{"): text.rfind("}") + 1] if "{" in text else text
    for blob in (candidate, text):
        try:
            data = json.loads(blob)
        except (json.JSONDecodeError, ValueError):
            continue
        if isinstance(data, dict):
            data = data.get("subgoals") or data.get("plan")
        if isinstance(data, list) and all(isinstance(x, str) for x in data):
            return [x.strip() for x in data if x.strip()]
        return []
    lines = text.splitlines()
    if any(_NUMBERED.match(line) for line in lines):  # "Sure! Here is the plan:\n1. ...": the list only
        lines = [line for line in lines if _NUMBERED.match(line) or not line.strip()]
        while lines and not lines[0].strip():
            lines.pop(0)
    out: list[str] = []
    for line in lines:
        if line.startswith("###"):
            break
        line = _NUMBERED.sub("", line).strip()
        if not line:
            if out:
                break
            continue
        out.append(line)
    return out
