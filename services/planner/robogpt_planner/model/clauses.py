"""An instruction that says its tasks in sequence, cut into one clause per task.

"Put the watch in a drawer, then wash a tomato slice. After that, put a hot potato slice on the
counter" is three tasks, each said the way an ALFRED goal is. The decoder reads a whole
instruction at once and, on several goals, often loses count (docs/planner_model.md); read one
clause at a time, each clause is one ALFRED-like goal and gets the template prior too.

Only explicit sequencing cuts: "then", "after that", "afterwards", "next", "finally", "lastly"
after a comma, a sentence end or "and". A clause that goes on with the object of the one before
("..., then put it in the fridge") or only walks somewhere ("go to the counter, then ...") is no
task of its own and stays with its neighbour. Anything else (a bare comma, "and") is left to the
decoder: "slice a tomato, put the knife in the sink and the slice in the fridge" is not cut.
"""

from __future__ import annotations

import re

_CUT = re.compile(
    r"[.;!?]\s+(?:and\s+)?(?:then|after that|afterwards|next|finally|lastly)\b,?\s*"
    r"|,\s*(?:and\s+)?(?:then|after that|afterwards|finally|lastly)\b,?\s+"
    r"|\s+and\s+(?:then|after that|finally|lastly)\b,?\s+",
    re.IGNORECASE,
)
# a clause that is no task of its own stays with its neighbour:
# - it goes on with the clause before's object: "put it in the fridge", or "the plate" named again
#   ("drop it onto a plate, then move the plate to the table" is one movable-receptacle task);
# - it is a list item with no verb ("the watch and then the CD in the drawer");
# - it only lights the lamp ("pick up the clock and then turn on the lamp" is one ALFRED task);
# - it only walks to where the next clause acts.
_GOES_ON = re.compile(r"^(?:(?:\w+\s+){0,2}(?:it|them|this|that one)\b|(?:the|a|an|two|three|four|five|both)\s"
                      r"|(?:turn|switch)\s+(?:on\s+)?(?:the\s+|a\s+)?(?:\w+\s+)?(?:lamp|light)s?\b(?:\s+on)?\s*$)",
                      re.IGNORECASE)
_THE = re.compile(r"^(?:\w+\s+){1,3}?the\s+(\w+)", re.IGNORECASE)
_ONLY_WALKS = re.compile(r"^(?:go|walk|head|move|turn|come)\s+(?:over\s+|back\s+)?(?:to|towards|around|left|right)\b"
                         r"(?!.*\b(?:put|place|pick|take|grab|set|drop|leave)\b)", re.IGNORECASE)


def clauses(text: str) -> list[str]:
    """The instruction's task clauses, each as a sentence ("Wash a tomato slice."); the text itself,
    as one item, when it names no sequence."""
    text = text.strip()
    cuts = list(_CUT.finditer(text))
    starts = [0] + [m.end() for m in cuts]
    ends = [m.start() for m in cuts] + [len(text)]
    pieces: list[tuple[int, int]] = []  # spans of the original text, neighbours merged
    walk_from: int | None = None
    for a, b in zip(starts, ends, strict=True):
        part = text[a:b].strip(" ,.;!?")
        if not part:
            continue
        if _ONLY_WALKS.match(part):
            walk_from = a if walk_from is None else walk_from
        elif pieces and walk_from is None and (_GOES_ON.match(part)
                                               or _names_again(part, text[slice(*pieces[-1])])):
            pieces[-1] = (pieces[-1][0], b)
        else:
            pieces.append((a if walk_from is None else walk_from, b))
            walk_from = None
    if walk_from is not None:
        pieces = pieces[:-1] + [(pieces[-1][0], len(text))] if pieces else [(walk_from, len(text))]
    if len(pieces) < 2:
        return [text]
    out = [text[a:b].strip(" ,.;!?") for a, b in pieces]
    return [p[:1].upper() + p[1:] + "." for p in out]


def _names_again(part: str, before: str) -> bool:
    """The clause's first "the X" is something the clause before already named."""
    m = _THE.match(part)
    if m is None:
        return False
    return re.search(rf"\b{re.escape(m.group(1).lower().removesuffix('s'))}", before.lower()) is not None
