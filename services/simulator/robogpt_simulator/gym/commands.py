"""The text variant's language: ALFWorld-style commands in, a description of the view out.

Commands (case and a trailing "." ignored; OBJ is a name such as "mug 1", "the fridge", "stove burner 2",
or an object id such as "Mug|+00.63|+00.71|+00.42"):

    go forward | move forward | move ahead           MoveAhead
    turn left | turn right                            RotateLeft | RotateRight
    look up | look down                               LookUp | LookDown
    pick up OBJ | take OBJ [from OBJ]                 PickupObject
    put [OBJ] in|on|in/on|into|onto OBJ               PutObject (the first OBJ, if given, must be
    move OBJ to OBJ                                   the held one; the second is the receptacle)
    open OBJ | close OBJ                              OpenObject | CloseObject
    turn on OBJ | use OBJ | turn off OBJ              ToggleObjectOn | ToggleObjectOff
    slice OBJ | cut OBJ                               SliceObject
    stop | done                                       Stop

Names: an object's type in lower case and its number among the episode's objects of that type, in
instance-table order ("countertop 2"); stable for the episode. A name without a number ("the fridge")
means the nearest visible one of that type. `admissible` lists the commands that make sense in the
current view (ALFWorld's `admissible_commands`); any other command is still tried.
"""

from __future__ import annotations

import re
import string
from dataclasses import dataclass

from robogpt_shared.contracts.simulator import ObjectState, Observation

CHARSET = frozenset(string.printable) - frozenset("\t\r\x0b\x0c")

NAV = {"go forward": "MoveAhead", "move forward": "MoveAhead", "move ahead": "MoveAhead", "go ahead": "MoveAhead",
       "forward": "MoveAhead", "turn left": "RotateLeft", "rotate left": "RotateLeft", "turn right": "RotateRight",
       "rotate right": "RotateRight", "look up": "LookUp", "look down": "LookDown", "stop": "Stop", "done": "Stop"}
_INTERACT = [
    (re.compile(r"(?:pick up|pickup|pick|take|grab|get) (?P<obj>.+?)(?: from .+)?"), "PickupObject"),
    (re.compile(r"(?:put|place) (?:(?P<held>.+?) )?(?:in/on|into|onto|in|on) (?P<obj>.+)"), "PutObject"),
    (re.compile(r"move (?P<held>.+?) to (?P<obj>.+)"), "PutObject"),
    (re.compile(r"open (?P<obj>.+)"), "OpenObject"),
    (re.compile(r"(?:close|shut) (?P<obj>.+)"), "CloseObject"),
    (re.compile(r"(?:turn|switch|toggle) on (?P<obj>.+)"), "ToggleObjectOn"),
    (re.compile(r"use (?P<obj>.+)"), "ToggleObjectOn"),
    (re.compile(r"(?:turn|switch|toggle) off (?P<obj>.+)"), "ToggleObjectOff"),
    (re.compile(r"(?:slice|cut) (?P<obj>.+)"), "SliceObject"),
]
_ARTICLE = re.compile(r"^(?:the|a|an|some) ")
_NAME = re.compile(r"(?P<type>[a-z][a-z _-]*?)\s*(?P<n>\d+)?")
_DONE = {"MoveAhead": "You move forward.", "RotateLeft": "You turn left.", "RotateRight": "You turn right.",
         "LookUp": "You look up.", "LookDown": "You look down.", "PickupObject": "You pick up {t}.",
         "PutObject": "You put {h} in/on {t}.", "OpenObject": "You open {t}.", "CloseObject": "You close {t}.",
         "ToggleObjectOn": "You turn on {t}.", "ToggleObjectOff": "You turn off {t}.", "SliceObject": "You slice {t}.",
         "Stop": "You stop."}


@dataclass(frozen=True)
class Command:
    action: str
    target: str | None = None  # the object reference as written (PutObject: the receptacle)
    held: str | None = None  # PutObject's "put X in ...": X


def clean(text: str) -> str:
    """`text` in the spaces' character set (anything else becomes "?")."""
    text = text.encode("ascii", "replace").decode("ascii")
    return "".join(c if c in CHARSET else "?" for c in text)


def parse(text: str) -> Command | None:
    """The command `text` says, or None when it is none of the grammar's."""
    words = " ".join(text.lower().split()).rstrip(".!")
    if words in NAV:
        return Command(NAV[words])
    for pattern, action in _INTERACT:
        m = pattern.fullmatch(words)
        if m:
            return Command(action, m["obj"], m.groupdict().get("held"))
    return None


def names(table: dict[int, tuple[str, str]]) -> dict[int, str]:
    """index -> "type n" (n counts the objects of the type in table order, from 1)."""
    counts: dict[str, int] = {}
    out = {}
    for index in sorted(table):
        kind = table[index][1].lower()
        counts[kind] = counts.get(kind, 0) + 1
        out[index] = f"{kind} {counts[kind]}"
    return out


def resolve(ref: str, table: dict[int, tuple[str, str]], visible: dict[str, float]) -> int | None:
    """The instance index `ref` names (an id, "type n", or "type": the nearest visible one), or None.
    `visible`: object id -> distance, of what is in view."""
    ref = _ARTICLE.sub("", ref.strip().lower())
    for index, (oid, _) in table.items():
        if oid.lower() == ref:
            return index
    m = _NAME.fullmatch(ref)
    if not m:
        return None
    kind = re.sub(r"[ _-]", "", m["type"])
    candidates = [i for i in sorted(table) if table[i][1].lower() == kind]
    if m["n"] is not None:
        n = int(m["n"])
        return candidates[n - 1] if 1 <= n <= len(candidates) else None
    seen = [i for i in candidates if table[i][0] in visible]
    if seen:
        return min(seen, key=lambda i: visible[table[i][0]])
    return candidates[0] if candidates else None


def done_text(action: str, target: str = "it", held: str = "it") -> str:
    return _DONE[action].format(t=target, h=held)


def _states(o: ObjectState, name_of: dict[str, str]) -> str:
    bits = []
    if o.openable:
        bits.append("open" if o.is_open else "closed")
    if o.toggleable:
        bits.append("on" if o.is_toggled else "off")
    bits += [w for w, on in (("sliced", o.is_sliced), ("hot", o.is_hot), ("cold", o.is_cold),
                             ("clean", o.is_clean), ("dirty", o.is_dirty)) if on]
    if o.parent_receptacle and o.parent_receptacle in name_of:
        bits.append(f"in/on {name_of[o.parent_receptacle]}")
    return f" ({', '.join(bits)})" if bits else ""


_FACING = {0: "north", 90: "east", 180: "south", 270: "west"}


def describe(obs: Observation, goal: str, feedback: str, name_of: dict[str, str], max_length: int) -> str:
    """The text observation: the task, what the last command did, the pose, the hand and the view."""
    pose = obs.pose
    yaw = round(pose.rotation) % 360
    facing = _FACING.get(yaw, f"{yaw} degrees from north")
    look = ("straight ahead" if round(pose.horizon) == 0 else
            f"{'down' if pose.horizon > 0 else 'up'} {abs(round(pose.horizon))} degrees")
    held = name_of.get(obs.held_object, obs.held_object) if obs.held_object else "nothing"
    seen = sorted((o for o in obs.visible_objects if o.object_id != obs.held_object), key=lambda o: o.distance)
    items = [f"{name_of.get(o.object_id, o.object_id)}{_states(o, name_of)}" for o in seen]
    head = (f"Your task is to: {goal or 'no task given'}\n{feedback}\n"
            f"You are facing {facing}, looking {look}. You are holding {held}.\nYou see: ")
    body = ", ".join(items) + "." if items else "nothing you can reach."
    text = clean(head + body)
    if len(text) > max_length:  # keep the head, cut the list
        text = text[:max_length - 4] + " ..."
    return text


def admissible(obs: Observation, name_of: dict[str, str]) -> list[str]:
    """ALFWorld's admissible commands for this view: navigation, what each visible object affords, stop."""
    out = ["go forward", "turn left", "turn right", "look up", "look down"]
    held = obs.held_object
    held_name = name_of.get(held, "") if held else ""
    knife = bool(held) and "Knife" in held.split("|")[0]
    for o in sorted(obs.visible_objects, key=lambda o: o.distance):
        n = name_of.get(o.object_id)
        if n is None or o.object_id == held:
            continue
        if o.pickupable and held is None:
            out.append(f"pick up {n}")
        if held and o.receptacle and not (o.openable and not o.is_open):
            out.append(f"put {held_name} in/on {n}")
        if o.openable:
            out.append(f"close {n}" if o.is_open else f"open {n}")
        if o.toggleable:
            out.append(f"turn off {n}" if o.is_toggled else f"turn on {n}")
        if knife and o.sliceable and not o.is_sliced:
            out.append(f"slice {n}")
    out.append("stop")
    return out
