"""The instruction's structure, read symbolically: which objects, how many, from where, with what
treatment, to where, in what order (`read_structure(text) -> [Goal] | None`).

The decoder reads an instruction as one bag of features and, beyond ALFRED's one-goal shape, loses
entities and count. Much of what it loses is said by the sentence's closed-class words, not its
content words, so it is read here from them. `segments.py` cuts the text and gives each object
mention its role (entity, destination, source, place); here the segments are read in order into
goals:

- **coordination**: a segment with entities and no destination is a list item that waits for the
  next destination ("the plate, the bowl and the cup go in the cabinet"), and inherits the
  treatment of the segment before it when it has no verb of its own ("wash the pot, the pan");
- **anaphora**: a segment with no entity ("put it on the counter", "heat one slice", "set both
  on the desk") acts on the waiting entities, or on the last goal;
- **quantity**: numbers, "both", "a couple of" count; "a second one" / "another" / "a third"
  count up the last goal; "do the same with X" copies the last goal's frame for X;
- **sources**: an openable container named as where the object is becomes the goal's container
  (the hidden block: Open C before Pickup);
- **constraints**: a segment that says an appliance is missing or broken ("no microwave", "the
  sink is clogged") or names the one to use ("use the tub") changes the expansion (spec/plan.md,
  "Beyond the seven ALFRED types"), never adds a goal; a placement into the fridge / microwave /
  sink is a placement, unless the object is then moved on from there (then it is the treatment).

The reading returns None when it cannot account for every entity (one with no destination and
nothing to borrow one from), or when a goal it builds breaks a rule; the caller then falls back to
the trained decoder.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import (
    Environment,
    Goal,
    PlanError,
    TaskType,
    adapt,
    expand_all,
    merge,
    parse_environment,
)

from robogpt_planner.lexicon import mentions, normalize
from robogpt_planner.model.segments import (
    BARE,
    EXISTENTIAL,
    LIGHT,
    MRECEPS,
    NUMBERS,
    ORDINALS,
    POINTING,
    SLICE,
    TREAT,
    Mention,
    carried,
    count_of,
    pointing_only_one,
    roles,
    segments,
    word_mentions,
)
from robogpt_planner.plan_validator import validate

T = TaskType
OPENABLE = frozenset({"Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box"})
LAMPS = frozenset({"DeskLamp", "FloorLamp"})
KNIVES = frozenset({"Knife", "ButterKnife"})
# the appliance each treatment happens in: named in that treatment's segment it is no destination
INSTRUMENTS = {"heat": {"Microwave", "StoveBurner", "StoveKnob", "Pan", "Pot"}, "cool": {"Fridge"},
               "clean": {"SinkBasin", "BathtubBasin", "Faucet"}}
# an object put in one of these and then moved on was treated there
TREATED_IN = {"Microwave": "heat", "Fridge": "cool", "SinkBasin": "clean"}
TASK_OF = {"heat": T.PICK_HEAT_THEN_PLACE, "cool": T.PICK_COOL_THEN_PLACE, "clean": T.PICK_CLEAN_THEN_PLACE}


@dataclass
class _Entity:
    type: str
    count: int = 1
    treat: set[str] = field(default_factory=set)
    sliced: bool = False
    container: str | None = None
    dest: str | None = None
    mrecep: str | None = None
    lamp: str | None = None
    instruments: set[str] = field(default_factory=set)

    @property
    def done(self) -> bool:
        return self.dest is not None or self.lamp is not None


class _Reader:
    def __init__(self) -> None:
        self.onto = load_ontology()
        self.units: list[_Entity] = []
        self.pending: list[_Entity] = []
        self.env = Environment()  # what the statements about the room say (`parse_environment`)
        self.lamps: list[str] = []
        self.forward_lamp: str | None = None
        self.prev_treat: set[str] = set()
        self.counted_up = False
        self.context: list[_Entity] = []
        self.forward_container: str | None = None
        self.forward_dest: str | None = None
        self.stating = False  # the segment before was a statement about the room
        self.slicing = False  # a segment so far said to slice something

    # --- one segment ---------------------------------------------------------------------------

    def segment(self, seg: str) -> None:
        words, found = word_mentions(seg)
        if not words or words[0] == "not":
            return
        said = parse_environment(seg)
        if said.constrains:  # "no microwave", "the sink is clogged", "use the tub", "the bread is cut"
            self.env = merge(self.env, said)
            self.context += [_Entity(t) for t in sorted(said.presliced)]
            self.stating = True
            return
        if self.stating and _names_only(words, found):  # "no microwave, just the stove and a pot",
            self.env = merge(self.env, said)  # "the kitchen has a fridge and a table": still the statement
            return
        statement = bool(EXISTENTIAL.search(" ".join(words)))
        self.stating = statement
        ms = roles(words, found, statement)
        if re.search(r"\bopen\b", seg):  # "open the cabinet, grab the soap bottle": the source, named first
            opened = [m for m in ms if m.type in OPENABLE]
            if opened:
                self.forward_container = opened[0].type
                ms = [m if m is opened[0] or not self.onto.objects[m.type].pickupable else replace(m, role="entity")
                      for m in ms if m is not opened[0]]
        onto = self.onto
        lamps = [m.type for m in ms if m.type in LAMPS]
        self.lamps += lamps
        treat = {t for t, rx in TREAT.items() if rx.search(seg)}
        sliced = bool(SLICE.search(seg))
        light = bool(LIGHT.search(seg)) or (bool(lamps) and bool(re.search(r"\b(?:under|by|beneath)\b", seg)))
        if sliced:  # "pick up the knife. slice the bread": the knife was the tool
            self.pending = [e for e in self.pending if e.type not in KNIVES]
        self.slicing = self.slicing or sliced
        # the knife is the tool: "cut an apple with a knife", "a knife and a slice", and "put the knife
        # down" after slicing (not "then wash the knife", nor a knife put somewhere)
        tool = (len(ms) > 1 and (sliced or any(x.type.endswith("Sliced") for x in ms))) or (
            self.slicing and not treat and not any(m.role == "dest" for m in ms))
        entities = [m for m in ms if m.type not in LAMPS and onto.objects[m.type].pickupable
                    and (m.role == "entity" or (light and m.role == "dest"))
                    and not (tool and m.type in KNIVES)]
        held = carried(words, entities)
        if held is not None:  # "a plate with a ladle on it": one object in a movable receptacle
            entities = [held[1]]
        first = entities[0].word if entities else len(words)
        bare = bool(entities) and set(words[:first]) <= BARE
        if not treat and bare:
            treat = set(self.prev_treat)
        self.prev_treat = treat
        if any(m.type == "Faucet" and m.role == "dest" for m in ms):  # "run the rag under the faucet"
            treat.add("clean")
        instruments = {m.type for m in ms if m.role != "place" and any(m.type in INSTRUMENTS[t] for t in treat)}
        dests = [m.type for m in ms if m.role == "dest" and m.type not in instruments and m.type not in LAMPS
                 and m.type in onto.receptacle_accepts and not (light and onto.objects[m.type].pickupable)]
        if statement and not entities:  # "the kitchen has a fridge": what the room holds, no goal
            return
        if not entities and not dests and not treat:  # "CD: drawer", "desk after", "the coffee table is its spot"
            dests = [m.type for m in ms if m.type in onto.receptacle_accepts and m.type not in LAMPS
                     and (self.pending or not onto.objects[m.type].pickupable) and m.role != "source"]
            if dests and not self.pending and not (self.units and set(words) & POINTING):
                self.forward_dest = dests[0]  # "sink: two dish sponges"
                return
        if light:
            dests = []  # "turn on the lamp on the dresser": where the lamp is
        sources = [m.type for m in ms if m.role == "source" and m.type in OPENABLE]
        if words[0] in ("move", "moving") and "from" in words:
            sources = []  # "move the rag from the cabinet to the tub": a relocation, as ALFRED writes it
        if sources and not entities and not dests and not treat and not self.pending:
            self.forward_container = sources[0]  # "out of the drawer: the remote"
            return
        number = next((NUMBERS[w] for w in words if w in NUMBERS and w != "both"), None)
        ordinal = next((w for w in words if w in ORDINALS), None)
        same = bool(re.search(r"\b(?:the same|same thing|repeat|likewise)\b", seg))
        pointing = bool(set(words) & POINTING)

        targets: list[_Entity] = []
        if entities:
            for m in entities:
                e = self._entity(m, words, ordinal, same, statement, bool(dests))
                if e is not None and e not in targets:
                    targets.append(e)
            if not targets:  # only counted up the last goal, or only said where something is
                return
        elif treat or sliced or dests or light or pointing:
            if ordinal is not None:
                self._count_up(None, ordinal)
                if not dests:
                    return
            targets = list(self.pending)
            if not targets and self.context and (pointing or treat or sliced or light):
                e = self.context.pop()
                self.pending.append(e)
                targets = [e]
            if not targets and self.units and (pointing or treat or sliced or light):
                last = self.units[-1]
                if dests and last.dest in TREATED_IN and last.treat <= {TREATED_IN[last.dest]} and not last.mrecep:
                    last.treat.add(TREATED_IN[last.dest])  # "a spin in the microwave; then it sits on a plate",
                    last.dest = None  # "put it in the sink and wash it. Then put it back in the fridge"
                elif (treat or light) and not dests and not sliced and not last.treat and not last.lamp \
                        and not last.mrecep:
                    last.treat |= treat  # "leave an apple on the counter, but chill it first"
                    if light:
                        last.lamp, last.dest = lamps[0] if lamps else None, None
                    last.instruments |= instruments
                    return
                elif treat or sliced or light:
                    last = _Entity(last.type)  # "put it on the counter, cut it, ..."
                else:
                    last = None
                if last is not None:
                    if last in self.units:
                        self.units.remove(last)
                    self.pending.append(last)
                    targets = [last]
            if not targets and light:
                self.forward_lamp = lamps[0] if lamps else "DeskLamp"
                return
            if not targets:
                return
            if number is not None and not pointing_only_one(words):  # "arrange three of the slices"
                for e in targets:
                    e.count = number if len(targets) == 1 else e.count
        elif number is not None and self.units and not self.counted_up:  # "(there are two)"
            self.units[-1].count = number
            return
        elif same and self.units and not self.counted_up:  # "and do the same"
            self.units[-1].count += 1
            self.counted_up = True
            return
        else:
            return
        self.counted_up = False
        for e in targets:
            if sources and e.container is None:
                e.container = sources[0]
        if statement and entities and not dests:  # "there 's a vase in the cabinet": known, not yet asked for
            for e in targets:
                if e in self.pending:
                    self.pending.remove(e)
                    self.context.append(e)
            return
        if held is not None:
            for e in targets:
                e.mrecep = held[0]
        for e in targets:
            e.treat |= treat
            e.instruments |= instruments
            e.sliced = e.sliced or (sliced and onto.objects.get(e.type) is not None and onto.objects[e.type].sliceable)
            if light or (self.forward_lamp and not dests):
                e.lamp = lamps[0] if lamps else self.forward_lamp or (self.lamps[0] if self.lamps else None)
                self.forward_lamp = None
        if dests:  # the destination of every entity still waiting: "the plate, the bowl and the cup go in ..."
            for e in self.pending:
                if not e.done:
                    e.dest = dests[0]
        for e in [e for e in self.pending if e.done]:
            self.pending.remove(e)
            self.units.append(e)

    def _base(self, t: str) -> str:
        info = self.onto.objects.get(t)
        return info.parent_type if t.endswith("Sliced") and info is not None and info.parent_type else t

    def _again(self, last: _Entity) -> _Entity:
        """The last goal's object again, for a new goal ("..., then cut it")."""
        e = _Entity(last.type)
        self.pending.append(e)
        return e

    def _count_up(self, t: str | None, ordinal: str) -> bool:
        for group in (self.pending, self.units):
            for e in reversed(group):
                if t is None or e.type == t:
                    n = ORDINALS[ordinal]
                    e.count = max(e.count + 1, n or 0) if n is None or n > e.count else e.count
                    self.counted_up = True
                    return True
        return False

    def _entity(self, m: Mention, words: list[str], ordinal, same, statement: bool, has_dest: bool) -> _Entity | None:
        t = self._base(m.type)
        sliced = m.type != t
        if ordinal is not None and not same and self._count_up(t, ordinal):
            return None
        if same and self.units:  # "do the same with a potato"
            last = self.units[-1]
            if last.type == t:
                last.count += 1
                self.counted_up = True
                return None
            e = replace(last, type=t, count=1, container=None, treat=set(last.treat), instruments=set(last.instruments))
            self.units.append(e)
            return None
        for group in (self.pending, self.context):
            for e in group:
                if e.type == t:
                    e.sliced |= sliced
                    if group is self.context and not statement:
                        self.context.remove(e)
                        self.pending.append(e)
                    return e
        last = self.units[-1] if self.units else None
        if last is not None and last.dest == t and t in MRECEPS and not last.mrecep and not last.lamp:
            last.mrecep, last.dest = t, None  # "X into the bowl, then the bowl to P"
            self.units.pop()
            self.pending.append(last)
            return last
        if not has_dest and not statement:  # "... and the loaf: slice it first"
            for e in reversed(self.units):
                if e.type == t:
                    return e
        n = count_of(words, m)
        e = _Entity(t, count=n, sliced=sliced)
        if self.forward_container and t != self.forward_container:
            e.container, self.forward_container = self.forward_container, None
        if self.forward_dest:
            e.dest, self.forward_dest = self.forward_dest, None
        self.pending.append(e)
        return e

    # --- the goals -----------------------------------------------------------------------------

    def goals(self) -> list[Goal] | None:
        if self.pending:
            if not self.units or not self.units[-1].dest:
                return None
            for e in self.pending:  # "... in the cabinet and also a clean bowl"
                e.dest = self.units[-1].dest
            self.units += self.pending
            self.pending = []
        if not self.units:
            return None
        out = []
        for e in self.units:
            g = self._goal(e)
            if g is None:
                return None
            out.append(g)
        return out

    def _goal(self, e: _Entity) -> Goal | None:
        if len(e.treat) > 1:
            return None
        container = None if e.sliced else e.container
        if e.lamp is not None:
            goal = Goal(T.LOOK_AT_OBJ_IN_LIGHT, e.type, sliced=e.sliced, toggle=e.lamp, container=container)
        elif e.dest is None:
            return None
        elif e.mrecep and e.treat:
            return None
        else:
            task = TASK_OF.get(next(iter(e.treat), None), T.PICK_AND_PLACE_SIMPLE)
            goal = Goal(T.PICK_AND_PLACE_WITH_MOVABLE_RECEP if e.mrecep else task, e.type, e.dest, mrecep=e.mrecep,
                        sliced=e.sliced, count=e.count if e.count > 1 else None, container=container)
        # the appliance named in the treatment's own words is the one to use ("warm it in a saucepan")
        goal = adapt(goal, replace(self.env, present=self.env.present | e.instruments,
                                   chosen=self.env.chosen | e.instruments))
        if goal.parent is None:
            return goal
        onto = self.onto
        held = f"{goal.object}Sliced" if goal.sliced else goal.object
        if not onto.accepts(goal.parent, goal.mrecep or held):
            return None
        if goal.mrecep and not onto.accepts(goal.mrecep, held):
            return None
        if goal.container is not None and not onto.accepts(goal.container, goal.object):
            return None
        return goal


_STATEMENT_WORDS = BARE | frozenset("just only but there is are 's we have got a".split())


def _names_only(words: list[str], found) -> bool:
    """Nothing but names and closed-class words: "just the stove", "a pot"."""
    named = {i for f in found for i in range(f.start, f.end)}
    return all(i in named or w in _STATEMENT_WORDS for i, w in enumerate(words))


def read_structure(text: str) -> list[Goal] | None:
    """The goals the instruction's structure states, in order; None when it does not account for
    every object it names or a goal breaks a rule."""
    reader = _Reader()
    for seg in segments(text):
        reader.segment(seg)
    goals = reader.goals()
    if not goals:
        return None
    try:
        steps = expand_all(goals)
    except PlanError:
        return None
    if validate(steps) is not None:
        return None
    return goals


def named_types(text: str) -> frozenset[str]:
    """The object types the text names (a sliced type also names its base type)."""
    onto = load_ontology()
    out = set()
    for m in mentions(normalize(text)):
        out.add(m.type)
        info = onto.objects.get(m.type)
        if m.type.endswith("Sliced") and info is not None and info.parent_type:
            out.add(info.parent_type)
    return frozenset(out)
