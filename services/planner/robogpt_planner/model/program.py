"""The program the network writes: a list of `Goal`s (robogpt_shared.plan), one per sub-task.

A goal is ALFRED's parameter tuple plus the spec's generalisations (count, container, heat source,
vessel, basin), so one program covers the seven ALFRED types and the quantity / hidden / prefix /
compound / long categories; `robogpt_shared.plan.expand_all` turns it into canonical steps. Here
each goal becomes a row of slot labels (class indices) for training, and back.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, TaskType

END = "END"
TASKS: tuple[str, ...] = (END, *(t.value for t in TaskType))
MAX_GOALS = 6
MAX_COUNT = 5
IGNORE = -100

# small closed slots: (name, choices); None is a real choice ("no container")
CONTAINERS: tuple[str | None, ...] = (None, "Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box")
TOGGLES = ("DeskLamp", "FloorLamp")
HEAT_SOURCES = ("Microwave", "StoveBurner")
VESSELS = ("Pan", "Pot")
BASINS = ("SinkBasin", "BathtubBasin")
MRECEPS = ("Bowl", "Box", "Cup", "Mug", "Pan", "Plate", "Pot")

# slot order in a label row
SLOTS = (
    "task", "object", "sliced", "parent", "mrecep", "toggle", "count",
    "container", "heat_source", "vessel", "basin",
)


@dataclass(frozen=True)
class Vocab:
    """The type vocabulary (every ontology type, sorted) and the static masks of the type slots."""

    types: tuple[str, ...]
    object_ok: tuple[bool, ...]   # pickupable
    parent_ok: tuple[bool, ...]   # a receptacle with acceptance rules

    def index(self, name: str) -> int:
        return self.types.index(name)


@cache
def vocab() -> Vocab:
    onto = load_ontology()
    types = tuple(sorted(onto.objects))
    return Vocab(
        types=types,
        object_ok=tuple(onto.objects[t].pickupable for t in types),
        parent_ok=tuple(t in onto.receptacle_accepts for t in types),
    )


def slot_sizes() -> dict[str, int]:
    n = len(vocab().types)
    return {
        "task": len(TASKS), "object": n, "sliced": 2, "parent": n, "mrecep": len(MRECEPS),
        "toggle": len(TOGGLES), "count": MAX_COUNT, "container": len(CONTAINERS),
        "heat_source": len(HEAT_SOURCES), "vessel": len(VESSELS), "basin": len(BASINS),
    }


def goal_labels(goal: Goal) -> list[int]:
    """One goal as a label row (IGNORE where the slot does not apply to its task type)."""
    goal = goal.normalized()
    v = vocab()
    t = goal.task_type
    row = dict.fromkeys(SLOTS, IGNORE)
    row["task"] = TASKS.index(t.value)
    row["object"] = v.index(goal.object)
    row["sliced"] = int(goal.sliced)
    row["count"] = min(goal.repeats, MAX_COUNT) - 1
    row["container"] = CONTAINERS.index(goal.container)
    if t is not TaskType.LOOK_AT_OBJ_IN_LIGHT:
        row["parent"] = v.index(goal.parent)
    else:
        row["toggle"] = TOGGLES.index(goal.toggle)
    if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP:
        row["mrecep"] = MRECEPS.index(goal.mrecep)
    if t is TaskType.PICK_HEAT_THEN_PLACE:
        row["heat_source"] = HEAT_SOURCES.index(goal.heat_source)
        if goal.heat_source == "StoveBurner":
            row["vessel"] = VESSELS.index(goal.vessel)
    if t is TaskType.PICK_CLEAN_THEN_PLACE:
        row["basin"] = BASINS.index(goal.basin)
    return [row[s] for s in SLOTS]


def end_labels() -> list[int]:
    return [TASKS.index(END)] + [IGNORE] * (len(SLOTS) - 1)


def program_labels(goals: list[Goal]) -> list[list[int]]:
    """The label rows of a program: one per goal, then END."""
    if not 1 <= len(goals) <= MAX_GOALS:
        raise ValueError(f"a program has 1..{MAX_GOALS} goals, got {len(goals)}")
    return [goal_labels(g) for g in goals] + [end_labels()]


def canonical_goal(goal: Goal) -> Goal:
    """The one spelling of a goal the network is trained on: repeated plain placing is
    pick_two_obj_and_place with a count (None when it is two), a count equal to the default is None."""
    goal = goal.normalized()
    t = goal.task_type
    if t is TaskType.PICK_AND_PLACE_SIMPLE and goal.repeats >= 2:
        t = TaskType.PICK_TWO_OBJ_AND_PLACE
    if t is TaskType.PICK_TWO_OBJ_AND_PLACE and goal.repeats == 1:
        t = TaskType.PICK_AND_PLACE_SIMPLE
    n = goal.repeats
    default = 2 if t is TaskType.PICK_TWO_OBJ_AND_PLACE else 1
    return Goal(
        task_type=t, object=goal.object, parent=goal.parent, mrecep=goal.mrecep, sliced=goal.sliced,
        toggle=goal.toggle, count=None if n == default else n, container=goal.container,
        heat_source=goal.heat_source, vessel=goal.vessel, basin=goal.basin,
    )


def goal_to_dict(goal: Goal) -> dict:
    """A goal as JSON (only the fields that differ from the defaults)."""
    out: dict = {"task_type": goal.task_type.value, "object": goal.object}
    for name, default in (("parent", None), ("mrecep", None), ("sliced", False), ("toggle", None),
                          ("count", None), ("container", None), ("heat_source", "Microwave"),
                          ("vessel", "Pan"), ("basin", "SinkBasin")):
        value = getattr(goal, name)
        if value != default:
            out[name] = value
    return out


def goal_from_dict(data: dict) -> Goal:
    return Goal(**{**data, "task_type": TaskType(data["task_type"])}).normalized()


def goal_from_labels(row: dict[str, int]) -> Goal:
    """The goal a decoded label row describes (slots that do not apply are ignored)."""
    v = vocab()
    t = TaskType(TASKS[row["task"]])
    n = row.get("count", 0) + 1
    default = 2 if t is TaskType.PICK_TWO_OBJ_AND_PLACE else 1
    look = t is TaskType.LOOK_AT_OBJ_IN_LIGHT
    heat = t is TaskType.PICK_HEAT_THEN_PLACE
    source = HEAT_SOURCES[row["heat_source"]] if heat else "Microwave"
    return Goal(
        task_type=t,
        object=v.types[row["object"]],
        sliced=bool(row["sliced"]),
        parent=None if look else v.types[row["parent"]],
        mrecep=MRECEPS[row["mrecep"]] if t is TaskType.PICK_AND_PLACE_WITH_MOVABLE_RECEP else None,
        toggle=TOGGLES[row["toggle"]] if look else None,
        count=None if n == default else n,
        container=CONTAINERS[row["container"]],
        heat_source=source,
        vessel=VESSELS[row["vessel"]] if heat and source == "StoveBurner" else "Pan",
        basin=BASINS[row["basin"]] if t is TaskType.PICK_CLEAN_THEN_PLACE else "SinkBasin",
    )
