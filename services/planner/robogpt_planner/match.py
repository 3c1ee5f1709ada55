"""Match: free-text subgoals ("find a fridge", "grab the butter knife", "put it in the microwave")
→ canonical steps, using the ontology and (optionally) sentence embeddings.

Each subgoal is split into clauses ("open the fridge, put the apple inside and close it"); each
clause gets an action from its verb and an object from the lexicon (`lexicon.py`), falling back to
the nearest type by MiniLM embedding when the words are not in the lexicon. A small context (the
object held, the receptacle the agent is at, the last object named) resolves "it" and fills in a
`Navigate R` when a clause puts something into a receptacle the agent is not at. The block verbs of
ALFRED's high-level actions ("heat / cool / clean the X") expand to the spec's blocks.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from robogpt_shared.contracts.plan import Action, PlanStep, step
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan.expand import clean, cool, heat

from robogpt_planner.lexicon import Mention, mentions, normalize

VERBS: list[tuple[str, str]] = [  # (regex over normalized text, action or block); first match by position
    (r"turn (?:\w+ ){0,3}?on|switch (?:\w+ ){0,3}?on|toggle (?:object )?on|power on|activate|start", "ToggleOn"),
    (r"turn (?:\w+ ){0,3}?off|switch (?:\w+ ){0,3}?off|toggle (?:object )?off|power off|deactivate|stop", "ToggleOff"),
    ((r"find|go to|go|walk|move to|move|head|navigat\w*|locate|approach|look for|search for|turn to|return to|face|"
     r"carry|bring|cross|step"), "Navigate"),
    (r"pick ?up|pick|grab|take|get|lift|remove|collect|retrieve", "Pickup"),
    (r"put|place|drop|set|leave|insert|deposit|store|throw|toss", "Put"),
    (r"open", "Open"),
    (r"close|shut", "Close"),
    (r"slice|cut|chop", "Slice"),
    (r"heat|warm|microwave|cook|fry|boil", "heat"),
    (r"cool|chill|refrigerate|freeze|cold", "cool"),
    (r"clean|wash|rinse|scrub", "clean"),
]
_VERB_RE = [(re.compile(rf"\b(?:{p})\b"), a) for p, a in VERBS]
_DONE = re.compile(r"^(?:done|stop|finish(?:ed)?|end|task complete\w*|nothing)$")
_SPLIT = re.compile(r"\s*(?:[,;.]\s*(?:and\s+)?(?:then\s+)?|\s+and then\s+|\s+then\s+|\s+and\s+(?=(?:{})\b))\s*".format(
    "|".join(p for p, _ in VERBS[2:8])
))
_PRONOUN = re.compile(r"\b(?:it|them|one|that|this|the object|the item)\b")
_INTO = re.compile(r"\b(?:in|into|on|onto|inside|in to|on to|on top of|to|at|under|next to|beside)\b")
_MOTION_PHRASES = re.compile(
    r"\b(?:take|make) (?:a |an |one |two |three |a few |few |several )?(?:\w+ )?steps?\b|"
    r"\bturn (?:to )?(?:the |your )?(?:left|right|around)\b|\blook (?:up|down)\b"
)
_FROM = re.compile(r"\b(?:from|out of|in|inside|within)\b")
_MOTION = {"left", "right", "forward", "forwards", "back", "backward", "backwards", "around", "ahead", "straight",
           "step", "steps", "half", "little", "bit", "towards", "toward", "then", "you", "your", "room", "way",
           "face", "facing", "over", "across", "turn", "walk", "go", "move", "again", "once", "where", "there"}
_STOP = {"the", "a", "an", "of", "some", "to", "up", "down", "in", "into", "on", "onto", "from", "with", "and"}

Embed = Callable[[str, Sequence[str]], tuple[str, float] | None]  # phrase, candidate types → best, similarity


class MatchError(ValueError):
    """A subgoal that maps to no valid step (no action verb, or no ALFRED type for its object)."""

    def __init__(self, subgoal: str, reason: str, *, unknown_object: bool = False) -> None:
        super().__init__(f"{reason}: {subgoal!r}")
        self.subgoal = subgoal
        self.reason = reason
        self.unknown_object = unknown_object  # else: no action in it at all


@dataclass
class Context:
    held: str | None = None
    at: str | None = None
    last: str | None = None
    last_item: str | None = None  # the last pickupable object named: what "it" usually is
    opened: set[str] = field(default_factory=set)  # opened explicitly by a subgoal, not yet closed
    contents: dict[str, list[str]] = field(default_factory=dict)  # what was put where


def _verb(clause: str) -> tuple[str, int] | None:
    hits = [(m.start(), m.end(), a) for rx, a in _VERB_RE if (m := rx.search(clause))]
    if not hits:
        return None
    start, end, action = min(hits)
    if action in ("ToggleOn", "ToggleOff"):
        return action, start  # "turn the lamp on": the object sits inside the verb phrase
    return action, end


def _has_object_words(rest: str) -> bool:
    return any(w not in _STOP and w not in _MOTION for w in rest.split())


class Matcher:
    """Maps subgoal lists to canonical steps. `embed` (optional) resolves words the lexicon lacks."""

    def __init__(self, embed: Embed | None = None, min_similarity: float = 0.55) -> None:
        self.embed = embed
        self.min_similarity = min_similarity
        self.ontology = load_ontology()

    def match(self, subgoals: Sequence[str]) -> list[PlanStep]:
        ctx = Context()
        steps: list[PlanStep] = []
        for subgoal in subgoals:
            steps += self.match_subgoal(subgoal, ctx)
        return steps

    def match_subgoal(self, subgoal: str, ctx: Context | None = None) -> list[PlanStep]:
        """The steps of one subgoal ([] for "done"); MatchError when it names no valid step."""
        ctx = ctx or Context()
        if not normalize(subgoal) or _DONE.match(normalize(subgoal)):
            return []
        raw = re.sub(r"(?<=[a-z])(?=[A-Z])", " ", subgoal).lower()
        out: list[PlanStep] = []
        for clause in (normalize(c) for c in _SPLIT.split(raw)):
            if clause and not _DONE.match(clause):
                for s in self._clause(clause, subgoal, ctx):
                    if out and s.action is Action.NAVIGATE and out[-1].action is Action.NAVIGATE:
                        out.pop()  # "turn left, go to the sink, then to the counter": the last place counts
                    if out and s.action is Action.CLOSE and out[-1] == s:
                        continue  # "put it in the fridge and close it": closed once
                    out.append(s)
        if not out:
            raise MatchError(subgoal, "no step (no action verb with an object)")
        return out

    # --- one clause ----------------------------------------------------------------------------

    def _clause(self, clause: str, subgoal: str, ctx: Context) -> list[PlanStep]:
        clause = " ".join(_MOTION_PHRASES.sub(" ", clause).split())
        verb = _verb(clause)
        if verb is None:
            return []  # "turn around", "wait": no step of its own
        action, verb_end = verb
        rest = clause[verb_end:]
        found = mentions(rest)
        objs = self.ontology.objects
        pronoun = bool(_PRONOUN.search(rest))

        def resolve(pred: Callable[[str], bool], fallback: str | None) -> str | None:
            """The object of this clause: named, else "it", else by embedding; None if no object words."""
            name = next((m.type for m in found if pred(m.type)), None)
            if name is None and fallback and pred(fallback) and (pronoun or not _has_object_words(rest)):
                return fallback
            if name is None and _has_object_words(rest):
                name = self._embed(rest, pred)
                if name is None:
                    raise MatchError(subgoal, f"no ALFRED object type for {action} in {rest.strip()!r}",
                                     unknown_object=True)
            return name

        steps: list[PlanStep] = []
        if action == "Navigate":
            to = re.search(r"\bto\b", rest)
            after_to = [m for m in found if to and m.start >= to.end()]
            found[:] = after_to or found  # "bring the soap over to the toilet": the place after "to"
            target = resolve(lambda t: True, ctx.last if pronoun else None)
            steps = [step("Navigate", target)] if target else []
        elif action == "Pickup":
            target = self._as_held(resolve(lambda t: objs[t].pickupable, ctx.last_item), ctx)
            if target:
                source = self._source(rest, found, ctx)
                source = None if source == target else source  # picking up the box itself
                if source is not None and not self._reachable(target, source, ctx):
                    # "find a fridge", "grab the butter knife": no knife goes in a fridge, go to it
                    steps = [step("Navigate", target), step("Pickup", target)]
                else:
                    steps = self._in_openable(source, ctx, [step("Pickup", target)])
        elif action == "Put":
            steps = self._put(rest, found, ctx, resolve)
        elif action in ("Open", "Close"):
            target = resolve(lambda t: t in self.ontology.openable, ctx.at)
            steps = [step(action, target)] if target else []
        elif action in ("ToggleOn", "ToggleOff"):
            target = resolve(_toggle_ok(objs), ctx.at)
            steps = [step(action, "StoveKnob" if target == "StoveBurner" else target)] if target else []
        elif action == "Slice":
            target = resolve(lambda t: objs[t].sliceable or bool(objs[t].parent_type), ctx.last_item)
            if target:
                inner = [step("Slice", objs[target].parent_type or target)]
                steps = self._in_openable(self._source(rest, found, ctx), ctx, inner)
        else:
            steps = self._block(action, found, ctx, resolve)
        for s in steps:
            _advance(ctx, s)
        return steps

    def _reachable(self, target: str, place: str, ctx: Context) -> bool:
        """Whether `target` can be picked up at `place`: put there earlier (also inside something put
        there), the sliced form of the object there, or a type `place` accepts."""
        info = self.ontology.objects[target]
        inside, todo = set(), [place]
        while todo:
            for x in ctx.contents.get(todo.pop(), ()):
                if x not in inside:
                    inside.add(x)
                    todo.append(x)
        return target in inside or info.parent_type == place or self.ontology.accepts(place, target)

    def _as_held(self, name: str | None, ctx: Context) -> str | None:
        """"the apple" while holding an apple slice means the slice."""
        if name and ctx.held and self.ontology.objects[ctx.held].parent_type == name:
            return ctx.held
        if name and ctx.last_item and self.ontology.objects[ctx.last_item].parent_type == name:
            return ctx.last_item
        return name

    def _source(self, rest: str, found: list[Mention], ctx: Context) -> str | None:
        """Where a Pickup takes from: an openable named after "from / out of / in", else where the agent is."""
        m = _FROM.search(rest)
        named = [x.type for x in found if m and x.start >= m.start() and self.ontology.objects[x.type].receptacle]
        return named[0] if named else ctx.at

    def _in_openable(self, receptacle: str | None, ctx: Context, inner: list[PlanStep]) -> list[PlanStep]:
        """Open and close an openable receptacle around `inner`, unless a subgoal opened it already.
        Not a Box: the spec puts into a movable receptacle without opening it."""
        if (not receptacle or receptacle not in self.ontology.openable or receptacle in ctx.opened
                or self.ontology.objects[receptacle].movable_receptacle):
            return inner
        return [step("Open", receptacle), *inner, step("Close", receptacle)]

    def _put(self, rest: str, found: list[Mention], ctx: Context, resolve) -> list[PlanStep]:
        objs = self.ontology.objects
        split = _INTO.search(rest)
        before = [m for m in found if split is None or m.start < split.start()]
        after = [m for m in found if split is not None and m.start >= split.start()]
        held = self._as_held(next((m.type for m in before if objs[m.type].pickupable), None), ctx) or ctx.held
        if held is None:
            held = resolve(lambda t: objs[t].pickupable, ctx.last_item)
        if held is None:
            return []
        receptacle = next((m.type for m in after if objs[m.type].receptacle and m.type != held), None)
        steps: list[PlanStep] = []
        if receptacle and receptacle != ctx.at:
            steps.append(step("Navigate", receptacle))
        return steps + self._in_openable(receptacle or ctx.at, ctx, [step("Put", held)])

    def _block(self, kind: str, found: list[Mention], ctx: Context, resolve) -> list[PlanStep]:
        objs = self.ontology.objects
        x = self._as_held(next((m.type for m in found if objs[m.type].pickupable), None), ctx) or ctx.held
        if x is None:
            x = resolve(lambda t: objs[t].pickupable, ctx.last_item)
        if x is None:
            return []
        named = {m.type for m in found}
        if kind == "heat":
            if "StoveBurner" in named:
                return heat(x, "StoveBurner", "Pot" if "Pot" in named else "Pan")
            return heat(x)
        if kind == "cool":
            return cool(x)
        return clean(x, "BathtubBasin" if "BathtubBasin" in named else "SinkBasin")

    def _embed(self, phrase: str, pred: Callable[[str], bool]) -> str | None:
        words = " ".join(w for w in phrase.split() if w not in _STOP and w not in _MOTION)
        if not words or self.embed is None:
            return None
        best = self.embed(words, [t for t in self.ontology.objects if pred(t)])
        if best is None or best[1] < self.min_similarity:
            return None
        return best[0]


def _toggle_ok(objs) -> Callable[[str], bool]:
    return lambda t: objs[t].toggleable or t in ("StoveKnob", "StoveBurner")


def _advance(ctx: Context, s: PlanStep) -> None:
    ctx.last = s.object
    if load_ontology().objects[s.object].pickupable:
        ctx.last_item = s.object
    if s.action is Action.NAVIGATE or (s.action in (Action.OPEN, Action.CLOSE) and ctx.at is None):
        ctx.at = s.object
    if s.action is Action.OPEN:
        ctx.opened.add(s.object)
    elif s.action is Action.CLOSE:
        ctx.opened.discard(s.object)
    elif s.action is Action.PICKUP:
        ctx.held, ctx.last = s.object, s.object
    elif s.action is Action.PUT:
        ctx.last, ctx.held = s.object, None
        if ctx.at:
            ctx.contents.setdefault(ctx.at, []).append(s.object)
