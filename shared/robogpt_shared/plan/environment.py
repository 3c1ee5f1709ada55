"""Environment context ("There is a stove and no microwave.") and how it changes a goal (spec/plan.md).

`parse_environment(text)` reads which of the few types that matter (heat source, vessel, washing
basin, lamp) are said to be present or absent; `adapt(goal, env)` applies the spec's rules:
heat on the StoveBurner in a Pan or Pot when there is no microwave, clean in the BathtubBasin
when there is no sink, light with the FloorLamp when there is no desk lamp.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

from robogpt_shared.plan.expand import Goal, TaskType

# Phrases for the types the rules look at, longest first so "desk lamp" wins over "lamp".
_TERMS: list[tuple[str, str]] = [
    ("microwave oven", "Microwave"),
    ("microwave", "Microwave"),
    ("stove burner", "StoveBurner"),
    ("stovetop", "StoveBurner"),
    ("stove", "StoveBurner"),
    ("cooktop", "StoveBurner"),
    ("burner", "StoveBurner"),
    ("oven", "StoveBurner"),
    ("frying pan", "Pan"),
    ("skillet", "Pan"),
    ("pan", "Pan"),
    ("pot", "Pot"),
    ("saucepan", "Pot"),
    ("kitchen sink", "SinkBasin"),
    ("sink", "SinkBasin"),
    ("washbasin", "SinkBasin"),
    ("bathtub", "BathtubBasin"),
    ("tub", "BathtubBasin"),
    ("desk lamp", "DeskLamp"),
    ("table lamp", "DeskLamp"),
    ("floor lamp", "FloorLamp"),
    ("standing lamp", "FloorLamp"),
    ("tall lamp", "FloorLamp"),
]
_TERM_RE = "|".join(re.escape(t) for t, _ in sorted(_TERMS, key=lambda p: -len(p[0])))
_TYPE = dict(_TERMS)
_NEG_BEFORE = re.compile(
    rf"\b(?:no|without|lacks?|lacking|missing|isn't an?|is not an?|there's no|doesn't have an?|"
    rf"does not have an?|not an?)\s+(?:\w+\s+){{0,2}}?({_TERM_RE})s?\b"
)
_NEG_AFTER = re.compile(
    rf"\b({_TERM_RE})(?:'s|s)?\s+(?:is\s+|are\s+)?(?:broken|missing|unavailable|out of order|"
    rf"not working|doesn't work|does not work|gone|unusable)\b"
)
_POS = re.compile(rf"\b({_TERM_RE})s?\b")


@dataclass(frozen=True)
class Environment:
    """Types the context names as present or absent (ontology names)."""

    present: frozenset[str] = field(default_factory=frozenset)
    absent: frozenset[str] = field(default_factory=frozenset)

    @property
    def empty(self) -> bool:
        return not self.present and not self.absent


def parse_environment(text: str | None) -> Environment:
    """The facts a context sentence states; any type mentioned but not negated counts as present."""
    if not text:
        return Environment()
    low = text.lower().replace("\u2019", "'")
    absent = {_TYPE[m.group(1)] for m in _NEG_BEFORE.finditer(low)}
    absent |= {_TYPE[m.group(1)] for m in _NEG_AFTER.finditer(low)}
    present = {_TYPE[m.group(1)] for m in _POS.finditer(low)} - absent
    return Environment(present=frozenset(present), absent=frozenset(absent))


def merge(*envs: Environment) -> Environment:
    absent = frozenset().union(*(e.absent for e in envs))
    present = frozenset().union(*(e.present for e in envs)) - absent
    return Environment(present=present, absent=absent)


def adapt(goal: Goal, env: Environment) -> Goal:
    """The goal as this environment requires (unchanged when nothing relevant is stated)."""
    if env.empty:
        return goal
    t = goal.task_type
    if t is TaskType.PICK_HEAT_THEN_PLACE and "Microwave" in env.absent:
        vessel = "Pot" if "Pot" in env.present and "Pan" not in env.present else "Pan"
        goal = replace(goal, heat_source="StoveBurner", vessel=vessel)
    if t is TaskType.PICK_CLEAN_THEN_PLACE and "SinkBasin" in env.absent and "BathtubBasin" not in env.absent:
        goal = replace(goal, basin="BathtubBasin")
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
        if "DeskLamp" in env.absent or (goal.toggle is None and "FloorLamp" in env.present):
            goal = replace(goal, toggle="FloorLamp")
        elif "FloorLamp" in env.absent and goal.toggle is None:
            goal = replace(goal, toggle="DeskLamp")
    return goal
