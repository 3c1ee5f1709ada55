"""Expansion of task parameters into the canonical plan, exactly per spec/plan.md.

A `Goal` is ALFRED's parameter tuple (task_type, O, P, M, sliced, L) plus the generalisations of
"Beyond the seven ALFRED types": a repeat count, a closed container the object starts in, and the
environment's choice of heat source, washing basin and lamp. `expand(goal)` turns one goal into
steps; `expand_all(goals)` concatenates several goals in the order given.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from enum import StrEnum

from robogpt_shared.contracts.plan import PlanStep, step
from robogpt_shared.ontology import canonical_type

OPENABLE = frozenset({"Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box"})
KNIFE = "Knife"


class TaskType(StrEnum):
    """ALFRED's seven task types."""

    PICK_AND_PLACE_SIMPLE = "pick_and_place_simple"
    LOOK_AT_OBJ_IN_LIGHT = "look_at_obj_in_light"
    PICK_CLEAN_THEN_PLACE = "pick_clean_then_place_in_recep"
    PICK_HEAT_THEN_PLACE = "pick_heat_then_place_in_recep"
    PICK_COOL_THEN_PLACE = "pick_cool_then_place_in_recep"
    PICK_TWO_OBJ_AND_PLACE = "pick_two_obj_and_place"
    PICK_AND_PLACE_WITH_MOVABLE_RECEP = "pick_and_place_with_movable_recep"


class PlanError(ValueError):
    """The parameters do not describe a plan (a missing slot, an unknown type)."""


@dataclass(frozen=True, slots=True)
class Goal:
    """One task: ALFRED's parameters plus the spec's generalisations.

    object      O, the base class ("Apple") when `sliced`; a sliced type ("AppleSliced") with
                sliced=False means the object is already cut, so there is no knife prefix.
    parent      P, the final receptacle (None for look_at_obj_in_light).
    mrecep      M, the movable receptacle (pick_and_place_with_movable_recep).
    toggle      L, the lamp (look_at_obj_in_light).
    count       how many objects; None = the type's own (2 for pick_two_obj_and_place, else 1).
    container   a closed receptacle O starts in ("hidden"): replaces the first obtain(X).
    heat_source "Microwave" (ALFRED) or "StoveBurner" (heated in `vessel`, a Pan or Pot).
    basin       where cleaning happens: "SinkBasin" (ALFRED) or "BathtubBasin".
    """

    task_type: TaskType
    object: str
    parent: str | None = None
    mrecep: str | None = None
    sliced: bool = False
    toggle: str | None = None
    count: int | None = None
    container: str | None = None
    heat_source: str = "Microwave"
    vessel: str = "Pan"
    basin: str = "SinkBasin"

    @property
    def repeats(self) -> int:
        if self.count is not None:
            return self.count
        return 2 if self.task_type is TaskType.PICK_TWO_OBJ_AND_PLACE else 1

    @property
    def target(self) -> str:
        """X: the object the plan carries (OSliced when sliced)."""
        return f"{self.object}Sliced" if self.sliced else self.object

    def normalized(self) -> Goal:
        """The same goal with every type name in the ontology's spelling; PlanError if unknown."""
        names = {}
        for slot in ("object", "parent", "mrecep", "toggle", "container", "heat_source", "vessel", "basin"):
            value = getattr(self, slot)
            if value is None:
                continue
            name = canonical_type(value)
            if name is None:
                raise PlanError(f"{slot} {value!r} is not an ALFRED object type")
            names[slot] = name
        return replace(self, task_type=TaskType(self.task_type), **names)


def openable(name: str) -> bool:
    return name in OPENABLE


def obtain(x: str) -> list[PlanStep]:
    return [step("Navigate", x), step("Pickup", x)]


def obtain_hidden(x: str, container: str) -> list[PlanStep]:
    """The object starts inside closed `container`: Navigate C, Open C, Pickup X, Close C."""
    if not openable(container):
        return [step("Navigate", container), step("Pickup", x)]
    return [step("Navigate", container), step("Open", container), step("Pickup", x), step("Close", container)]


def place(x: str, receptacle: str) -> list[PlanStep]:
    steps = [step("Navigate", receptacle)]
    if openable(receptacle):
        steps.append(step("Open", receptacle))
    steps.append(step("Put", x))
    if openable(receptacle):
        steps.append(step("Close", receptacle))
    return steps


def slice_prefix(o: str) -> list[PlanStep]:
    return [
        step("Navigate", KNIFE),
        step("Pickup", KNIFE),
        step("Navigate", o),
        step("Slice", o),
        step("Put", KNIFE),
        step("Pickup", f"{o}Sliced"),
    ]


def heat(x: str, source: str = "Microwave", vessel: str = "Pan") -> list[PlanStep]:
    if source == "StoveBurner":
        return [
            step("Navigate", vessel),
            step("Put", x),
            step("Pickup", vessel),
            step("Navigate", "StoveBurner"),
            step("Put", vessel),
            step("ToggleOn", "StoveKnob"),
            step("ToggleOff", "StoveKnob"),
            step("Pickup", x),
        ]
    return [
        step("Navigate", "Microwave"),
        step("Open", "Microwave"),
        step("Put", x),
        step("Close", "Microwave"),
        step("ToggleOn", "Microwave"),
        step("ToggleOff", "Microwave"),
        step("Open", "Microwave"),
        step("Pickup", x),
        step("Close", "Microwave"),
    ]


def cool(x: str) -> list[PlanStep]:
    return [
        step("Navigate", "Fridge"),
        step("Open", "Fridge"),
        step("Put", x),
        step("Close", "Fridge"),
        step("Open", "Fridge"),
        step("Pickup", x),
        step("Close", "Fridge"),
    ]


def clean(x: str, basin: str = "SinkBasin") -> list[PlanStep]:
    return [
        step("Navigate", basin),
        step("Put", x),
        step("ToggleOn", "Faucet"),
        step("ToggleOff", "Faucet"),
        step("Pickup", x),
    ]


def _need(goal: Goal, slot: str) -> str:
    value = getattr(goal, slot)
    if not value:
        raise PlanError(f"{goal.task_type.value} needs a {slot}")
    return value


def _first_obtain(goal: Goal) -> list[PlanStep]:
    if goal.sliced:
        return slice_prefix(goal.object)
    if goal.container:
        return obtain_hidden(goal.target, goal.container)
    return obtain(goal.target)


def _body(goal: Goal, x: str) -> list[PlanStep]:
    """Everything after obtain(X) for one repetition of the goal."""
    t = goal.task_type
    if t in (TaskType.PICK_AND_PLACE_SIMPLE, TaskType.PICK_TWO_OBJ_AND_PLACE):
        return place(x, _need(goal, "parent"))
    if t is TaskType.LOOK_AT_OBJ_IN_LIGHT:
        lamp = _need(goal, "toggle")
        return [step("Navigate", lamp), step("ToggleOn", lamp)]
    if t is TaskType.PICK_CLEAN_THEN_PLACE:
        return clean(x, goal.basin) + place(x, _need(goal, "parent"))
    if t is TaskType.PICK_HEAT_THEN_PLACE:
        return heat(x, goal.heat_source, goal.vessel) + place(x, _need(goal, "parent"))
    if t is TaskType.PICK_COOL_THEN_PLACE:
        return cool(x) + place(x, _need(goal, "parent"))
    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP:
        m = _need(goal, "mrecep")
        return [step("Navigate", m), step("Put", x), step("Pickup", m)] + place(m, _need(goal, "parent"))
    raise PlanError(f"unknown task type {t!r}")


def expand(goal: Goal) -> list[PlanStep]:
    """The canonical plan of one goal. The first repetition starts with the knife prefix (sliced)
    or the hidden block (container); later repetitions start with plain obtain(X)."""
    goal = goal.normalized()
    if goal.repeats < 1:
        raise PlanError("count must be at least 1")
    x = goal.target
    steps: list[PlanStep] = []
    for i in range(goal.repeats):
        steps += _first_obtain(goal) if i == 0 else obtain(x)
        steps += _body(goal, x)
    return steps


def expand_all(goals: Iterable[Goal]) -> list[PlanStep]:
    """Several goals in one instruction: the plans of each part, in order."""
    steps: list[PlanStep] = []
    for goal in goals:
        steps += expand(goal)
    return steps
