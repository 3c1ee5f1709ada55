"""The instruction's structure, read symbolically: which objects, how many, from where, with what
treatment, to where, in what order (`read_structure(text) -> [Goal] | None`).

The decoder reads an instruction as one bag of features and, beyond ALFRED's one-goal shape, loses
entities and count. Much of what it loses is said by the sentence's closed-class words, not its
content words, so it is read here from them:

- **segments**: the text is cut at punctuation, "and", "then", numbered items;
- **roles**: each object the lexicon finds is a *destination* when a destination preposition
  (to / in / on / into / ...) comes before it, a *source* after "from" / "out of" or a locative
  ("is in", "sitting in", "kept in", "look in"), else an *entity*;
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
the trained decoder. Words are only the lexicon's (`lexicon.py`), a few closed classes below, and
one small list of verbs per treatment.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import Goal, PlanError, TaskType, expand_all

from robogpt_planner.lexicon import mentions, normalize
from robogpt_planner.plan_validator import validate

T = TaskType
OPENABLE = frozenset({"Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box"})
LAMPS = frozenset({"DeskLamp", "FloorLamp"})
MRECEPS = frozenset({"Bowl", "Box", "Cup", "Mug", "Pan", "Plate", "Pot"})
# the appliance each treatment happens in: named in that treatment's segment it is no destination
INSTRUMENTS = {"heat": {"Microwave", "StoveBurner", "StoveKnob", "Pan", "Pot"}, "cool": {"Fridge"},
               "clean": {"SinkBasin", "BathtubBasin", "Faucet"}}
# an object put in one of these and then moved on was treated there
TREATED_IN = {"Microwave": "heat", "Fridge": "cool", "SinkBasin": "clean"}
TASK_OF = {"heat": T.PICK_HEAT_THEN_PLACE, "cool": T.PICK_COOL_THEN_PLACE, "clean": T.PICK_CLEAN_THEN_PLACE}

_TREAT = {
    "heat": re.compile(r"\b(?:heat\w*|re-?heat\w*|warm\w*|hot|cook\w*|fry|fried|fries|frying|nuke\w*|zap\w*|"
                       r"microwaved|microwaving|microwave(?= (?:the|a|an|one|it|them|that|some|two|three|\d)\b))\b"),
    "cool": re.compile(r"\b(?:chill\w*|cool|cools|cooled|cooling|cold|colder|refrigerat\w*|freeze|frozen)\b"),
    "clean": re.compile(r"\b(?:wash|washes|washed|washing|rinse\w*|rinsing|clean|cleans|cleaned|cleaning|scrub\w*)\b"),
}
_SLICE = re.compile(r"\b(?:slice|slices|sliced|slicing|cut|cuts|chop\w*|dice|diced|dicing|halve\w*|in half)\b")
_PRESLICED = re.compile(r"\b(?:already|earlier|before|pre-?sliced|pre-?cut)\b|\b(?:is|are|was|were|been)\s+(?:\w+\s+)?"
                        r"(?:sliced|cut|chopped|diced|halved)\b")
_LIGHT = re.compile(r"\b(?:look(?:s|ing)? at|examine\w*|inspect\w*|study|studying|read|check(?:ing)? out|shine|"
                    r"(?:turn|switch|flip|click)(?:s|ed|ing|ped)? (?:\w+ ){0,3}on|light (?:\w+ )?up|in (?:\w+ )?light)\b")
_NEGATED_AFTER = re.compile(r"^(?:'s |is |are |was |has |have |seems |appears )*(?:not |n't |been )*"
                            r"(?:broken|dead|missing|gone|clogged|unavailable|unusable|out of (?:order|use|service)|"
                            r"doesn't|does not|won't|will not|isn't|is not|not working|off limits|busted|kaput|unplugged|"
                            r"has no|have no|is without)\b")
_NEGATED_BEFORE = re.compile(r"\b(?:no|without|lacks?|lacking|missing|not an?|isn't an?|there's no|"
                             r"doesn't have an?|does not have an?|don't have an?|never)\s+(?:\w+\s+){0,2}$")
_USE = re.compile(r"^(?:so |and |but )?(?:please )?(?:use|using)\b")
_CUT = re.compile(r"\s*(?:[.;!?:]+(?:\s+|$)|[()]|,|\s-+>?\s|\s(?=\d\)\s?)|\d\)|\band\b|\bthen\b|\bafter that\b|"
                  r"\bafterwards\b|\blast of all\b|\blastly\b|\bfinally\b|\bthough\b|\bso that\b|\bso\b(?= use)|"
                  r"\bbefore\b|\bwhile\b)\s*")

DEST = frozenset("to into in on onto inside under atop across at near beside by over".split())
SOURCE = frozenset("from off".split())
COPULA = frozenset("is are 's was were been".split())
# before a preposition, these say where the object is now, not where it goes
LOCATIVE = frozenset("sitting kept stored hiding hidden left lying".split())
SEARCH = frozenset("look search check rummage".split())
EXISTENTIAL = re.compile(r"\b(?:there 's|there is|there are|theres|we keep|i keep|you keep|they keep|we store)\b|^(?:in|inside|somewhere)\b")
BARE = frozenset("the a an some then and also both all my your our its his her this that these those another one "
                 "of too plus two three four five 2 3 4 5 x2 x3 x4 little big small clean dirty".split())
POINTING = frozenset("it them em 'em that this those these both all each one ones slice slices piece pieces half "
                     "halves".split())
NUMBERS = {"two": 2, "three": 3, "four": 4, "five": 5, "2": 2, "3": 3, "4": 4, "5": 5, "both": 2, "couple": 2,
           "pair": 2, "x2": 2, "x3": 3, "x4": 4, "x5": 5}
ORDINALS = {"second": 2, "another": None, "third": 3, "fourth": 4}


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


@dataclass
class _Mention:
    type: str
    word: int      # index of its first word
    role: str      # "entity" | "dest" | "source"


def _segments(text: str) -> list[str]:
    text = text.lower().replace("\u2019", "'").replace("->", " to ").replace("&", " and ")
    text = re.sub(r"\bn\b", "and", text)
    text = re.sub(r"(?<=\w)'s\b", " 's", text)
    return [s.strip() for s in _CUT.split(text) if s and s.strip()]


def _is_source_here(words: list[str], at: int) -> bool:
    """The preposition at `at` says where the object is now: "is in", "that 's sitting in",
    "'s been left in", "look in"."""
    before = words[max(0, at - 3):at]
    if before and before[-1] in SEARCH:
        return True
    return any(w in COPULA for w in before) and (before[-1] in COPULA or before[-1] in LOCATIVE)


def _roles(words: list[str], found, statement: bool = False) -> list[_Mention]:
    """Each mention's role; `statement`: the segment says where things are ("there 's a vase in
    the cabinet"), so every place in it is a source."""
    out: list[_Mention] = []
    prev_end = 0
    located = statement
    for m in found:
        start = m.start
        if out and not words[prev_end:start]:  # "desk drawer": the last noun is the head
            out[-1] = _Mention(m.type, out[-1].word, out[-1].role)
            prev_end = m.end
            continue
        between = words[prev_end:start]
        role = "entity"
        for j in range(len(between) - 1, -1, -1):
            w = between[j]
            if (w == "from" or (w == "off" and out) or (w == "of" and j > 0 and between[j - 1] == "out")):
                role = "source"
                break
            if w in DEST:
                located = located or _is_source_here(words, prev_end + j)
                role = "source" if located else "dest"  # "in the box on the shelf": both where it is
                break
        if role == "entity" and (set(between) & _BESIDE or any(x.role == "dest" for x in out)):
            role = "place"  # "left of the tomato", "on the counter by the other knife": where, not what
        out.append(_Mention(m.type, start, role))
        prev_end = m.end
    return out


def _word_mentions(seg: str):
    """The lexicon's mentions of a segment, with word offsets instead of character offsets."""
    norm = normalize(seg)
    words = norm.split()

    @dataclass
    class W:
        type: str
        start: int
        end: int

    found = [W(m.type, len(norm[:m.start].split()), len(norm[:m.end].split())) for m in mentions(norm)]
    return words, found


KNIVES = frozenset({"Knife", "ButterKnife"})
_WITH = frozenset({"with", "containing", "holding"})
_BESIDE = frozenset("left right front behind next beside near between by".split())


def _carried(words: list[str], entities: list[_Mention]) -> tuple[str, _Mention] | None:
    """("Plate", the ladle) for "a plate with a ladle (in it)": a movable receptacle, then "with" and
    one object."""
    if len(entities) != 2 or entities[0].type not in MRECEPS:
        return None
    between = set(words[entities[0].word + 1:entities[1].word])
    return (entities[0].type, entities[1]) if between & _WITH else None


def pointing_only_one(words: list[str]) -> bool:
    return "one" in words and not any(w in NUMBERS for w in words)


def _count_of(words: list[str], m: _Mention) -> int:
    """The count said just before the mention: "three forks", "both pillows", "a couple of knives"."""
    before = words[max(0, m.word - 4):m.word]
    for w in reversed(before):
        if w in NUMBERS:
            plural = any(x.endswith("s") for x in words[m.word:m.word + 4])
            return NUMBERS[w] if w != "both" or plural else 1
    return 1


class _Reader:
    def __init__(self) -> None:
        self.onto = load_ontology()
        self.units: list[_Entity] = []
        self.pending: list[_Entity] = []
        self.absent: set[str] = set()
        self.present: set[str] = set()
        self.presliced: set[str] = set()
        self.lamps: list[str] = []
        self.forward_lamp: str | None = None
        self.prev_treat: set[str] = set()
        self.counted_up = False
        self.context: list[_Entity] = []
        self.forward_container: str | None = None
        self.forward_dest: str | None = None

    # --- one segment ---------------------------------------------------------------------------

    def environment(self, seg: str, words: list[str], found) -> bool:
        """A statement about the room: an appliance missing / broken, or the one to use. True when
        the segment says nothing else."""
        stated = False
        for m in found:
            info = self.onto.objects.get(m.type)
            if info is None or info.pickupable and m.type not in ("Pan", "Pot"):
                continue
            before, after = " ".join(words[:m.start]) + " ", " ".join(words[m.end:])
            if _NEGATED_AFTER.match(after) or _NEGATED_BEFORE.search(before):
                self.absent.add(m.type)
                stated = True
        if _USE.match(seg):
            self.present |= {m.type for m in found}
            return True
        return stated

    def segment(self, seg: str) -> None:
        words, found = _word_mentions(seg)
        if not words or words[0] == "not":
            return
        if self.environment(seg, words, found):
            return
        statement = bool(EXISTENTIAL.search(" ".join(words)))
        ms = _roles(words, found, statement)
        if re.search(r"\bopen\b", seg):  # "open the cabinet, grab the soap bottle": the source, named first
            opened = [m for m in ms if m.type in OPENABLE]
            if opened:
                self.forward_container = opened[0].type
                ms = [m if m is opened[0] or not self.onto.objects[m.type].pickupable else replace(m, role="entity")
                      for m in ms if m is not opened[0]]
        onto = self.onto
        lamps = [m.type for m in ms if m.type in LAMPS]
        self.lamps += lamps
        treat = {t for t, rx in _TREAT.items() if rx.search(seg)}
        sliced = bool(_SLICE.search(seg))
        light = bool(_LIGHT.search(seg)) or (bool(lamps) and bool(re.search(r"\b(?:under|by|beneath)\b", seg)))
        entities = [m for m in ms if m.type not in LAMPS and onto.objects[m.type].pickupable
                    and (m.role == "entity" or (light and m.role == "dest"))
                    and not (m.type in KNIVES and len(ms) > 1  # "cut an apple with a knife", "a knife and a slice"
                             and (sliced or any(x.type.endswith("Sliced") for x in ms)))]
        carried = _carried(words, entities)
        if carried is not None:  # "a plate with a ladle on it": one object in a movable receptacle
            entities = [carried[1]]
        if sliced and _PRESLICED.search(seg):  # "the bread has already been cut": no knife
            cut = {self._base(m.type) for m in entities}
            self.presliced |= cut or {e.type for e in self.pending[-1:]}
            self.context += [_Entity(t) for t in cut]
            return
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
                if dests and last.dest in TREATED_IN and not last.treat and not last.mrecep:
                    last.treat.add(TREATED_IN[last.dest])  # "a spin in the microwave; then it sits on a plate"
                    last.dest = None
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
        if carried is not None:
            for e in targets:
                e.mrecep = carried[0]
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

    def _entity(self, m: _Mention, words: list[str], ordinal, same, statement: bool, has_dest: bool) -> _Entity | None:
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
        n = _count_of(words, m)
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
        onto = self.onto
        if len(e.treat) > 1:
            return None
        presliced = e.type in self.presliced and onto.objects.get(f"{e.type}Sliced") is not None
        obj, sliced = (f"{e.type}Sliced", False) if presliced and e.sliced or presliced else (e.type, e.sliced)
        if obj.endswith("Sliced") or sliced:
            container = None
        else:
            container = e.container
        count = e.count if e.count > 1 else None
        if e.lamp is not None:
            lamp = e.lamp
            if lamp in self.absent:
                lamp = next(iter(LAMPS - {lamp}))
            return Goal(T.LOOK_AT_OBJ_IN_LIGHT, obj, sliced=sliced, toggle=lamp, container=container)
        if e.dest is None:
            return None
        treat = next(iter(e.treat), None)
        if e.mrecep:
            if treat:
                return None
            task = T.PICK_AND_PLACE_WITH_MOVABLE_RECEP
        else:
            task = TASK_OF.get(treat, T.PICK_AND_PLACE_SIMPLE)
        stated = e.instruments | self.present
        heat_source, vessel, basin = "Microwave", "Pan", "SinkBasin"
        if task is T.PICK_HEAT_THEN_PLACE and ("Microwave" in self.absent or
                                               (stated & {"StoveBurner", "Pan", "Pot"} and "Microwave" not in stated)):
            heat_source = "StoveBurner"
            vessel = "Pot" if "Pot" in stated and "Pan" not in stated else "Pan"
        if task is T.PICK_CLEAN_THEN_PLACE and ("SinkBasin" in self.absent or
                                                ("BathtubBasin" in stated and "SinkBasin" not in stated)):
            basin = "BathtubBasin"
        goal = Goal(task, obj, e.dest, mrecep=e.mrecep, sliced=sliced, count=count, container=container,
                    heat_source=heat_source, vessel=vessel, basin=basin)
        holder = e.mrecep or (f"{obj}Sliced" if sliced else obj)
        if not onto.accepts(e.dest, holder) or (e.mrecep and not onto.accepts(e.mrecep, f"{obj}Sliced" if sliced else obj)):
            return None
        if container is not None and not onto.accepts(container, obj):
            return None
        return goal


def read_structure(text: str) -> list[Goal] | None:
    """The goals the instruction's structure states, in order; None when it does not account for
    every object it names or a goal breaks a rule."""
    reader = _Reader()
    for seg in _segments(text):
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
