"""An instruction read word by word, for the structure reader (`structure.py`): where it is cut into
segments, which objects each segment names and in what role, and what its closed-class words say
(counts, pointing, the treatment verbs).

- **segments**: the text is cut at punctuation, "and", "then", "before", numbered items, arrows;
- **roles**: each object the lexicon finds is a *destination* when a destination preposition
  (to / in / on / into / ...) comes before it, a *source* after "from" / "out of" or a locative
  ("is in", "sitting in", "kept in", "look in"), a *place* when it only says where something else
  is ("left of the tomato", a second place after a destination), else an *entity*;
- **quantity**: numbers, "both", "a couple of" before a mention count it.

Words are only the lexicon's (`lexicon.py`), the closed classes below, and one small list of verbs
per treatment.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from robogpt_planner.lexicon import mentions, normalize

MRECEPS = frozenset({"Bowl", "Box", "Cup", "Mug", "Pan", "Plate", "Pot"})

TREAT = {
    "heat": re.compile(r"\b(?:heat\w*|re-?heat\w*|warm\w*|hot|cook\w*|fry|fried|fries|frying|nuke\w*|zap\w*|"
                       r"microwaved|microwaving|microwave(?= (?:the|a|an|one|it|them|that|some|two|three|\d)\b))\b"),
    "cool": re.compile(r"\b(?:chill\w*|cool|cools|cooled|cooling|cold|colder|refrigerat(?!or)\w*|freeze|frozen)\b"),
    "clean": re.compile(r"\b(?:wash|washes|washed|washing|rinse\w*|rinsing|clean|cleans|cleaned|cleaning|scrub\w*)\b"),
}
SLICE = re.compile(r"\b(?:slice|slices|sliced|slicing|cut|cuts|chop\w*|dice|diced|dicing|halve\w*|in half)\b")
LIGHT = re.compile(r"\b(?:look(?:s|ing)? at|examine\w*|inspect\w*|study|studying|read|check(?:ing)? out|shine|"
                   r"(?:turn|switch|flip|click)(?:s|ed|ing|ped)? (?:\w+ ){0,3}on|light (?:\w+ )?up|in (?:\w+ )?light)\b")
_CUT = re.compile(r"\s*(?:[.;!?:]+(?:\s+|$)|[()]|,|\s-+>?\s|\s(?=\d\)\s?)|\d\)|\band\b|\bthen\b|\bafter that\b|"
                  r"\bafterwards\b|\blast of all\b|\blastly\b|\bfinally\b|\bthough\b|\bso that\b|\bso\b(?= use)|"
                  r"\bbefore\b|\bwhile\b)\s*")

DEST = frozenset("to into in on onto inside under atop across at near beside by over".split())
COPULA = frozenset("is are 's was were been be got r".split())
# before a preposition, these say where the object is now, not where it goes
LOCATIVE = frozenset("sitting kept stored hiding hidden left lying".split())
# after a copula, the words of a passive that says where the object was put: "was put away in"
PASSIVE = LOCATIVE | frozenset("put placed set away been tucked stashed shoved".split())
SEARCH = frozenset("look search check rummage".split())
# verbs that take an object from where it is: "find the soap inside the cabinet", "take the cup on the table"
# (and slicing verbs: "cut the bread on the table" is where it lies)
FETCH = SEARCH | frozenset("find grab fetch retrieve remove pull collect dig take pick cut slice chop dice halve".split())
STATIC = frozenset("in inside within".split())  # a place, not a direction
# verbs whose "in / on C" is where the object goes (unlike move / take / bring, whose "in C" may say
# which object: "move the pot in the sink to the stove")
PLACING = frozenset("put puts place places set sets stick leave drop stand lay pop".split())
DIRECTIONAL = frozenset("to into onto".split())
EXISTENTIAL = re.compile(r"\b(?:there 's|there is|there are|theres|there (?:should|might|may|must|will|could|would) be|"
                         r"we keep|i keep|you keep|they keep|we store|you 'll find|you will find|you can find|"
                         r"(?:someone|somebody|i|we|they) (?:left|stored|kept|hid|stashed|tucked)|"
                         r"(?:has|have|had) (?:a|an|some|only|just|two|three|four))\b|"
                         r"^(?:in|inside|somewhere)\b")
BARE = frozenset("the a an some then and also both all my your our its his her this that these those another one "
                 "of too plus two three four five 2 3 4 5 x2 x3 x4 little big small clean dirty".split())
POINTING = frozenset("it them em 'em that this those these both all each one ones slice slices piece pieces half "
                     "halves".split())
NUMBERS = {"two": 2, "three": 3, "four": 4, "five": 5, "2": 2, "3": 3, "4": 4, "5": 5, "both": 2, "couple": 2,
           "pair": 2, "x2": 2, "x3": 3, "x4": 4, "x5": 5}
ORDINALS = {"second": 2, "another": None, "third": 3, "fourth": 4}
_WITH = frozenset({"with", "containing", "holding"})
_BESIDE = frozenset("left right front behind next beside near between by".split())
RELATIVE = frozenset("under beneath below above over near beside by behind".split())  # where, beside another


@dataclass(frozen=True)
class Found:
    """A lexicon mention, in words: `start` is its first word, `end` the word after its last."""

    type: str
    start: int
    end: int


@dataclass
class Mention:
    type: str
    word: int      # index of its first word
    role: str      # "entity" | "dest" | "source" | "place"
    prep: str = ""  # the destination preposition that gave a dest or source its role ("in", "to", ...)


def segments(text: str) -> list[str]:
    text = text.lower().replace("\u2019", "'").replace("->", " to ").replace("&", " and ")
    text = re.sub(r"\bn\b", "and", text)
    text = re.sub(r"(?<=\w)'(s|ll)\b", r" '\1", text)
    # "throw the egg away", "toss it out": into the garbage
    text = re.sub(r"\b(throw|toss|chuck)(\s+(?:\w+\s+){0,3}?)(?:away|out)\b", r"\1\2into the garbage", text)
    return [s.strip() for s in _CUT.split(text) if s and s.strip()]


def word_mentions(seg: str) -> tuple[list[str], list[Found]]:
    """The segment's words and the lexicon's mentions in it, with word offsets instead of
    character offsets."""
    norm = normalize(seg)
    found = [Found(m.type, len(norm[:m.start].split()), len(norm[:m.end].split())) for m in mentions(norm)]
    return norm.split(), found


def _is_source_here(words: list[str], at: int) -> bool:
    """The preposition at `at` says where the object is now: "is in", "that 's sitting in",
    "'s been left in", "look in"."""
    before = words[max(0, at - 3):at]
    if before and (before[-1] in SEARCH or before[-1] in LOCATIVE):  # "look in", "the pencil stored in"
        return True
    copulas = [i for i, w in enumerate(before) if w in COPULA]
    return bool(copulas) and all(w in PASSIVE for w in before[copulas[-1] + 1:])  # "is in", "was put away in"


def _beside(between: list[str]) -> bool:
    """The words before a mention say it is beside something: "next to", "left of", "to the right of"
    (not the verb in "someone left the mug")."""
    for i, w in enumerate(between):
        if w in ("left", "right"):
            if between[i + 1:i + 2] == ["of"] or between[i - 1:i] == ["the"]:
                return True
        elif w in _BESIDE:
            return True
    return False


def roles(words: list[str], found: list[Found], statement: bool = False) -> list[Mention]:
    """Each mention's role; `statement`: the segment says where things are ("there 's a vase in
    the cabinet"), so every place in it is a source."""
    out: list[Mention] = []
    prev_end = 0
    located = statement
    for m in found:
        start = m.start
        if out and not words[prev_end:start]:  # "desk drawer": the last noun is the head
            out[-1] = replace(out[-1], type=m.type)
            prev_end = m.end
            continue
        between = words[prev_end:start]
        role, prep, beside = "entity", "", _beside(between)
        for j in range(len(between) - 1, -1, -1):
            w = between[j]
            if (w == "from" or (w == "off" and out) or (w == "of" and j > 0 and between[j - 1] == "out")):
                role = "source"
                break
            if w in DEST:
                prep = "" if beside else w  # "next to the sink" says where, not whither
                if j > 0 and between[j - 1] == "from":  # "from inside the fridge"
                    role = "source"
                    break
                if w in DIRECTIONAL and not statement:  # "stored in the drawer, over to the desk"
                    role = "dest"
                    break
                located = located or _is_source_here(words, prev_end + j)
                fetched = (w in STATIC or w == "on") and bool(out) and any(x in FETCH for x in words[:out[0].word])
                role = "source" if located or fetched else "dest"  # "in the box on the shelf": both where it is
                if role == "dest" and w in RELATIVE and out and out[-1].role == "source" and set(between[:j]) <= BARE:
                    role = "place"  # "from the cabinet under the sink": where the source is
                break
        if role == "entity" and (beside or any(x.role == "dest" for x in out)):
            role = "place"  # "left of the tomato", "on the counter by the other knife": where, not what
        out.append(Mention(m.type, start, role, prep))
        prev_end = m.end
    verbless = bool(out) and set(words[:out[0].word]) <= BARE  # no verb before the object: "the lettuce in the fridge"
    for k, m in enumerate(out):
        later = out[k + 1:]
        bare = k > 0 and verbless
        placed = bool(set(words[:m.word]) & PLACING)  # "put the mug in the microwave, then to ...": a placement
        if m.role == "dest" and not placed and m.prep in STATIC | {"on"} and any(
                x.role == "dest" and x.prep and (x.prep in ("to", "onto") or bare) for x in later):
            out[k] = replace(m, role="source")  # "the pot in the sink to the stove", "pen in drawer -> desk"
        elif (m.role == "entity" and later and any(w in SEARCH for w in words[:m.word])
              and "for" in words[m.word:later[0].word]):
            out[k] = replace(m, role="source")  # "check the fridge for a bowl"
    return out


def carried(words: list[str], entities: list[Mention]) -> tuple[str, Mention] | None:
    """("Plate", the ladle) for "a plate with a ladle (in it)": a movable receptacle, then "with" and
    one object."""
    if len(entities) != 2 or entities[0].type not in MRECEPS:
        return None
    between = set(words[entities[0].word + 1:entities[1].word])
    return (entities[0].type, entities[1]) if between & _WITH else None


def pointing_only_one(words: list[str]) -> bool:
    return "one" in words and not any(w in NUMBERS for w in words)


def count_of(words: list[str], m: Mention) -> int:
    """The count said just before the mention: "three forks", "both pillows", "a couple of knives"."""
    before = words[max(0, m.word - 4):m.word]
    for w in reversed(before):
        if w in NUMBERS:
            plural = any(x.endswith("s") for x in words[m.word:m.word + 4])
            return NUMBERS[w] if w != "both" or plural else 1
    return 1
