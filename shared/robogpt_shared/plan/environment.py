"""Environment statements ("There is no microwave.", "the sink is clogged, use the tub", "the bread
is already sliced") and how they change a goal (spec/plan.md, "Beyond the seven ALFRED types").

`parse_environment(text)` reads, for the few types the rules look at (heat source, vessel, washing
basin, lamp, and the sliceable foods), which are named (present), said to be missing or unusable
(absent), named as the one to use (chosen), or said to be cut already (presliced). `adapt(goal,
env)` applies the rules: heat on the StoveBurner in a Pan or Pot when there is no microwave or the
stove is the one to use, clean in the BathtubBasin when there is no sink or the tub is the one to
use, light with the other lamp when the named one is missing, use the sliced type (no knife) of
an object already cut. Every backend reads statements here: the template on the whole text, the
robo backend's structure reader segment by segment.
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
    ("fry pan", "Pan"),
    ("skillet", "Pan"),
    ("pan", "Pan"),
    ("pot", "Pot"),
    ("cooking pot", "Pot"),
    ("saucepan", "Pot"),
    ("kitchen sink", "SinkBasin"),
    ("sink basin", "SinkBasin"),
    ("sink", "SinkBasin"),
    ("washbasin", "SinkBasin"),
    ("bathtub", "BathtubBasin"),
    ("bath tub", "BathtubBasin"),
    ("tub", "BathtubBasin"),
    ("desk lamp", "DeskLamp"),
    ("table lamp", "DeskLamp"),
    ("lamp", "DeskLamp"),
    ("floor lamp", "FloorLamp"),
    ("standing lamp", "FloorLamp"),
    ("tall lamp", "FloorLamp"),
    ("apple", "Apple"),
    ("bread", "Bread"),
    ("loaf", "Bread"),
    ("lettuce", "Lettuce"),
    ("cabbage", "Lettuce"),
    ("potato", "Potato"),
    ("tomato", "Tomato"),
]
_TYPE = dict(_TERMS)
SLICEABLE = frozenset({"Apple", "Bread", "Lettuce", "Potato", "Tomato"})
LAMPS = frozenset({"DeskLamp", "FloorLamp"})
_TERM = "(" + "|".join(re.escape(t) for t, _ in sorted(_TERMS, key=lambda p: -len(p[0]))) + r")(?:e?s)?\b"
_MENTION = re.compile(rf"\b{_TERM}")
_NEG_BEFORE = re.compile(
    r"\b(?:no|without|lacks?|lacking|missing|not an?|isn't an?|is not an?|there's no|doesn't have an?|"
    rf"does not have an?|don't have an?|never)\s+(?:\w+\s+){{0,2}}?{_TERM}"
)
_NEG_AFTER = re.compile(
    rf"\b{_TERM}\s*(?:'s\s+|is\s+|are\s+|was\s+|has\s+|have\s+|seems\s+|appears\s+)*(?:not\s+|n't\s+|been\s+)*"
    r"(?:broken|dead|missing|gone|clogged|blocked|jammed|unavailable|unusable|not usable|out of (?:order|use|service|action)|"
    r"can't be used|cannot be used|doesn't|does not|"
    r"won't|will not|isn't|is not|not working|(?:stopped|quit) working|broke(?: down)?|died|gave out|"
    r"on the fritz|out of commission|off limits|busted|kaput|unplugged|has no|have no|is without)\b"
)
# a clause is one statement: "the microwave is broken, so use the stove" is two
_CLAUSE = re.compile(r"[.;!?:,()]|\s-+>?\s|\b(?:and|then|though|before|while|so|but)\b")
_USE = re.compile(r"^\s*(?:please\s+)?(?:use|using)\b")
_SLICED = re.compile(r"\b(?:slice|slices|sliced|slicing|cut|cuts|chop\w*|dice|diced|dicing|halve\w*|"
                     r"in half)\b")
_ALREADY = re.compile(r"\b(?:already|earlier|pre-?sliced|pre-?cut)\b|"
                      r"\b(?:is|are|was|were|been)\s+(?:\w+\s+)?(?:sliced|cut|chopped|diced|halved)\b")


@dataclass(frozen=True)
class Environment:
    """What the text states about the room (ontology type names): named and not negated (present),
    missing or unusable (absent), the one to use (chosen), already cut (presliced)."""

    present: frozenset[str] = field(default_factory=frozenset)
    absent: frozenset[str] = field(default_factory=frozenset)
    chosen: frozenset[str] = field(default_factory=frozenset)
    presliced: frozenset[str] = field(default_factory=frozenset)

    @property
    def constrains(self) -> bool:
        """Whether it says something that can change a goal (only naming a type does not)."""
        return bool(self.absent or self.chosen or self.presliced)

    @property
    def empty(self) -> bool:
        return not self.present and not self.constrains


def _types(rx: re.Pattern[str], text: str) -> set[str]:
    return {_TYPE[m.group(1)] for m in rx.finditer(text)}


def parse_environment(text: str | None) -> Environment:
    """The facts the text states, clause by clause; a type named and not negated counts as present."""
    if not text:
        return Environment()
    low = text.lower().replace("\u2019", "'")
    absent = _types(_NEG_BEFORE, low) | _types(_NEG_AFTER, low)
    absent &= {t for t in _TYPE.values() if t not in SLICEABLE}
    chosen: set[str] = set()
    presliced: set[str] = set()
    for clause in _CLAUSE.split(low):
        if _USE.match(clause):
            chosen |= _types(_MENTION, clause)
        if _SLICED.search(clause) and _ALREADY.search(clause):
            presliced |= _types(_MENTION, clause) & SLICEABLE
    present = _types(_MENTION, low) - absent - SLICEABLE
    return Environment(present=frozenset(present), absent=frozenset(absent),
                       chosen=frozenset(chosen - absent - SLICEABLE), presliced=frozenset(presliced))


def merge(*envs: Environment) -> Environment:
    absent = frozenset().union(*(e.absent for e in envs))
    return Environment(present=frozenset().union(*(e.present for e in envs)) - absent, absent=absent,
                       chosen=frozenset().union(*(e.chosen for e in envs)) - absent,
                       presliced=frozenset().union(*(e.presliced for e in envs)))


def adapt(goal: Goal, env: Environment) -> Goal:
    """The goal as this environment requires (unchanged when nothing relevant is stated)."""
    if env.empty:
        return goal
    t = goal.task_type
    if goal.object in env.presliced:  # the sliced type, no knife; a slice is never in a closed container
        goal = replace(goal, object=f"{goal.object}Sliced", sliced=False, container=None)
    if t is TaskType.PICK_HEAT_THEN_PLACE and ("Microwave" in env.absent or (
            env.chosen & {"StoveBurner", "Pan", "Pot"} and "Microwave" not in env.chosen)):
        vessel = "Pot" if "Pot" in env.present and "Pan" not in env.present else "Pan"
        goal = replace(goal, heat_source="StoveBurner", vessel=vessel)
    if t is TaskType.PICK_CLEAN_THEN_PLACE and (
            ("SinkBasin" in env.absent and "BathtubBasin" not in env.absent)
            or ("BathtubBasin" in env.chosen and "SinkBasin" not in env.chosen)):
        goal = replace(goal, basin="BathtubBasin")
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
        lamp = goal.toggle
        if lamp is None:
            lamp = ("FloorLamp" if "DeskLamp" in env.absent or "FloorLamp" in env.present
                    else "DeskLamp" if "FloorLamp" in env.absent else None)
        elif lamp in env.absent:
            lamp = next(iter(LAMPS - {lamp}))
        goal = replace(goal, toggle=lamp)
    return goal
