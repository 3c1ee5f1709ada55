"""Canonical steps as the natural-language subgoals S_n an LLM writes ("find a fridge", ...).

Used to write the template backend's subgoals, the few-shot examples of the hf/openai prompts, and
the labelled set the Match stage is measured on (Match reads these phrases back into steps).
"""

from __future__ import annotations

from collections.abc import Sequence

from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.ontology import load_ontology

from robogpt_planner.type_names import words

_CONTAINERS = frozenset({"SinkBasin", "BathtubBasin", "GarbageCan", "Bowl", "Pot", "Pan", "Mug", "Cup",
                         "LaundryHamper", "Sink", "Bathtub", "Cart", "Box"})


def subgoals(plan: Sequence[PlanStep]) -> list[str]:
    """One phrase per step; `Put` names the receptacle of the latest `Navigate` (if it is one)."""
    objects = load_ontology().objects
    out: list[str] = []
    at: str | None = None
    for s in plan:
        obj = words(s.object)
        match s.action:
            case Action.NAVIGATE:
                at = s.object
                out.append(f"find a {obj}")
            case Action.PICKUP:
                out.append(f"pick up the {obj}")
            case Action.PUT:
                receptacle = at is not None and at in objects and objects[at].receptacle
                if not receptacle:
                    out.append(f"put down the {obj}")
                else:
                    prep = "in" if at in _CONTAINERS or objects[at].openable else "on"
                    out.append(f"put the {obj} {prep} the {words(at)}")
            case Action.OPEN:
                out.append(f"open the {obj}")
            case Action.CLOSE:
                out.append(f"close the {obj}")
            case Action.TOGGLE_ON:
                out.append(f"turn on the {obj}")
            case Action.TOGGLE_OFF:
                out.append(f"turn off the {obj}")
            case Action.SLICE:
                out.append(f"slice the {obj}")
    return out
