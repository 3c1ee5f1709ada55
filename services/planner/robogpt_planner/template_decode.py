"""From per-slot classifier scores to one consistent goal (the template backend's "expand" half).

The best-scoring combination (sum of the slots' decision values) among those the ontology allows:
the type decides which slots are filled (look_at: a lamp and no parent; movable: a movable
receptacle; the rest: a parent only); the parent must accept the object (or, for movable, the
receptacle, which must accept the object); `sliced` only for sliceable objects. So the decoded
goal always expands to a valid plan.

Then the few text rules a Prompter/FILM-style planner has beyond ALFRED's parameters: a number
("three pencils") sets the count, and what the text states about the room (`parse_environment`)
applies the spec's stove / bathtub / other-lamp / already-sliced rules.
"""

from __future__ import annotations

import re
from dataclasses import replace

from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, TaskType, adapt, parse_environment

from robogpt_planner.slots import NONE

Scores = dict[str, dict[str, float]]
LAMPS = ("DeskLamp", "FloorLamp")
_MISSING = -1e3  # a class the model never saw is as good as impossible
_NUMBERS = {"three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10}
_COUNT = re.compile(r"\b(three|four|five|six|seven|eight|nine|ten|[3-9]|10)\s+(?!times\b|minutes?\b|seconds?\b)\w")


def _top(scores: dict[str, float], k: int) -> list[tuple[str, float]]:
    return sorted(scores.items(), key=lambda kv: -kv[1])[:k]


def decode_goal(scores: Scores, k: int = 4) -> Goal:
    """The highest-scoring consistent ALFRED goal."""
    ont = load_ontology()

    def s(slot: str, label: str) -> float:
        return scores[slot].get(label, _MISSING)

    best: tuple[float, Goal] | None = None

    def consider(value: float, goal: Goal) -> None:
        nonlocal best
        if best is None or value > best[0]:
            best = (value, goal)

    for task, task_score in scores["task_type"].items():
        t = TaskType(task)
        for obj, obj_score in _top(scores["object"], k):
            if obj == NONE:
                continue
            info = ont.objects.get(obj)
            for sliced in (False, True):
                if sliced and not (info and info.sliceable):
                    continue
                x = f"{obj}Sliced" if sliced else obj
                base = task_score + obj_score + s("sliced", str(sliced))
                if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
                    for lamp in LAMPS:
                        value = base + s("toggle", lamp) + s("parent", NONE) + s("mrecep", NONE)
                        consider(value, Goal(t, obj, sliced=sliced, toggle=lamp))
                    continue
                for parent, parent_score in _top(scores["parent"], k):
                    if parent == NONE:
                        continue
                    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP:
                        for m, m_score in _top(scores["mrecep"], 3):
                            if m != NONE and ont.accepts(m, x) and ont.accepts(parent, m):
                                value = base + parent_score + m_score + s("toggle", NONE)
                                consider(value, Goal(t, obj, parent, mrecep=m, sliced=sliced))
                    elif ont.accepts(parent, x):
                        value = base + parent_score + s("mrecep", NONE) + s("toggle", NONE)
                        consider(value, Goal(t, obj, parent, sliced=sliced))
    if best is None:  # cannot happen with a fitted model over ALFRED's classes; kept as a clear error
        raise ValueError("no consistent goal among the top classes")
    return best[1]


def apply_text_rules(goal: Goal, instruction: str, prefix: str | None) -> Goal:
    """The count rule, then the environment's (`adapt`: stove / bathtub / other lamp / already
    sliced; spec/plan.md, "Beyond the seven ALFRED types")."""
    low = instruction.lower()
    m = _COUNT.search(low)
    if m and goal.task_type in (TaskType.PICK_AND_PLACE_SIMPLE, TaskType.PICK_TWO_OBJ_AND_PLACE):
        word = m.group(1)
        goal = replace(goal, task_type=TaskType.PICK_AND_PLACE_SIMPLE, count=_NUMBERS.get(word) or int(word))
    env = parse_environment(" ".join(p for p in (prefix, instruction) if p))
    return adapt(goal, env)
