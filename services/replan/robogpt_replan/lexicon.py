"""The phrases Re-Plan embeds for each ontology type, read from `data/types.yaml`.

Raw CamelCase names embed poorly ("Table" vs "Desk" is 0.51 with MiniLM), so every type is
represented by several short phrases, its *views*:

- `names`: the type name split into words ("coffee table") plus its aliases ("couch" for Sofa);
- `kind`: the class within which things stand in for each other ("table" for Desk and DiningTable);
- `is_a`: broader categories ("fruit", "seat") that a free-text target may name.

A target that is an ontology type is compared, through its names and kind, with each candidate's
names and kind; a free-text target is compared, as written, with each candidate's names, kind and
is_a. See docs/replan.md for why.

WordNet 3.0 (`data/wordnet.yaml`, built by robogpt_replan.wordnet_build) adds the names people use:
each type's synset lemmas join its aliases ("lav", "john", "spigot", "watering pot"), and so do its
direct hyponyms named as a kind of it, each synset whole: one of its names ends in the type's own
head word ("frying pan", "sofa bed"; "ballpoint pen" brings "biro"), as a word of its own or closing
a one-word compound ("teacup", "stockpot"). A hyponym none of whose names
does ("toast" for bread; "coffeepot" for pot, which pulls a pot towards the kettle) names another
thing too often.
Its hypernyms join is_a ("cookware", "icebox"). A WordNet lemma that names another type (its split
name or a types.yaml alias) stays out, and so does a hyponym that holds one ("coffee table book"),
or one WordNet gives to two types ("chest": a box and a dresser), or one types.yaml uses as another
type's kind or is_a ("stool", a Footstool's category, among WordNet's names of the toilet).

`data/colloquial.yaml` adds, by hand, the few names people use that WordNet 3.0 does not give the
type at all ("cooktop", "kleenex", the British "salt cellar"), each with a note of what WordNet lacks.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from importlib import resources

import yaml

from robogpt_shared.ontology import load_ontology

_CAMEL = re.compile(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])")
_ARTICLES = re.compile(r"^(?:a|an|the|some)\s+")


def split_name(name: str) -> str:
    """`"CoffeeTable"` → `"coffee table"`, `"TVStand"` → `"tv stand"`, `"CD"` → `"cd"`."""
    return " ".join(_CAMEL.sub(" ", name).replace("_", " ").replace("-", " ").lower().split())


def normalize_text(text: str) -> str:
    """A free-text target as it is embedded: CamelCase split, lower case, no leading article."""
    return _ARTICLES.sub("", split_name(text.strip()))


def head_word(phrase: str) -> str:
    """The word of a compound name that says what kind of thing it is: the last one ("wine glass" →
    "glass"), or the last one after "of" ("bar of soap" → "soap", "inside of the bathtub" →
    "bathtub"); a possessive is dropped. A one-word phrase is its own head."""
    words = phrase.split()
    if "of" in words[1:-1]:
        words = words[len(words) - 1 - words[::-1].index("of") + 1:]
    return words[-1].removesuffix("'s") if words else phrase


def is_compound(phrase: str) -> bool:
    return len(phrase.split()) > 1


@dataclass(frozen=True, slots=True)
class TypeEntry:
    name: str
    aliases: tuple[str, ...]
    kind: str
    is_a: tuple[str, ...]
    gloss: str

    @property
    def names(self) -> tuple[str, ...]:
        """The split type name first, then the aliases, without repeats."""
        return tuple(dict.fromkeys((split_name(self.name), *self.aliases)))

    @property
    def type_views(self) -> tuple[str, ...]:
        """What this type is called, compared with a target that is a type: names and kind."""
        return tuple(dict.fromkeys((*self.names, self.kind)))

    @property
    def text_views(self) -> tuple[str, ...]:
        """What a present object of this type can be called by free text: names, kind, is_a."""
        return tuple(dict.fromkeys((*self.type_views, *self.is_a)))


class LexiconError(ValueError):
    pass


def _phrases(value: object, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v.strip() for v in value):
        raise LexiconError(f"{where}: expected a list of non-empty strings")
    return tuple(normalize_text(v) for v in value)


def _data(name: str) -> object:
    return yaml.safe_load(resources.files("robogpt_replan").joinpath("data", name).read_text())


@cache
def load_lexicon() -> dict[str, TypeEntry]:
    """Every ontology type's entry, with WordNet's names; LexiconError if a file and the ontology disagree."""
    hand = load_hand_lexicon()
    colloquial = load_colloquial()
    owned = {n: name for name, e in hand.items() for n in e.names}
    wordnet = _data("wordnet.yaml") or {}
    if not isinstance(wordnet, dict) or set(wordnet) - set(hand):
        raise LexiconError("wordnet.yaml: expected a mapping of ontology type names")
    def heads(name: str) -> set[str]:
        return {n.split()[-1] for n in hand[name].names}

    def headed(word: str, name: str) -> bool:
        """Named as a kind of the type: its last word is the type's head ("ballpoint pen"), or ends in
        it after a word of its own ("stockpot", "teacup": a closed compound)."""
        last = word.split()[-1]
        return any(last == h or (last.endswith(h) and len(last) - len(h) >= 3) for h in heads(name))

    def kind_names(lemmas: list[str], name: str) -> list[str]:
        """A hyponym synset's names when one of them is headed by the type's; of those, the one-word
        names ("biro" with "ballpoint pen") and the compounds headed by it: "slop basin" (with "slop
        bowl") is a basin, so it stays out."""
        names = [normalize_text(x) for x in lemmas]
        if not any(headed(x, name) for x in names):
            return []
        return [x for x in names if not is_compound(x) or headed(x, name)]

    synonyms = {name: [normalize_text(x) for x in (w or {}).get("synonyms", [])] for name, w in wordnet.items()}
    kinds = {name: [x for kind in (w or {}).get("hyponyms", []) for x in kind_names(kind, name)]
             for name, w in wordnet.items()}
    extra = {name: synonyms[name] + kinds[name] for name in wordnet}
    claims: dict[str, set[str]] = {}
    for name, words in extra.items():
        for x in words:
            claims.setdefault(x, set()).add(name)
    kinds_of: dict[str, set[str]] = {}  # a category the hand lexicon puts other types in ("stool", "basin")
    for name, e in hand.items():
        for c in (e.kind, *e.is_a):
            kinds_of.setdefault(c, set()).add(name)
    kept = {name: [x for x in words if owned.get(x, name) == name and claims[x] == {name}
                   and kinds_of.get(x, set()) <= {name}]
            for name, words in extra.items()}
    named = {**{x: name for name, words in kept.items() for x in words}, **owned}
    out = {}
    for name, e in hand.items():
        w = wordnet.get(name) or {}
        mine = [x for x in kept.get(name, []) if x in synonyms.get(name, ()) or not any(
            other != name and f" {n} " in f" {x} " for n, other in named.items())]
        aliases = tuple(dict.fromkeys((*e.aliases, *mine, *colloquial.get(name, {}))))
        is_a = tuple(dict.fromkeys((*e.is_a, *(normalize_text(x) for x in (*w.get("hypernyms", []),
                                                                            *w.get("broader", []))))))
        out[name] = TypeEntry(name=name, aliases=aliases, kind=e.kind, is_a=is_a, gloss=e.gloss)
    return out


@cache
def load_colloquial() -> dict[str, dict[str, str]]:
    """`data/colloquial.yaml`: type -> {name: what WordNet lacks}, hand-written names for what WordNet 3.0
    has nothing ("cooktop", "kleenex"); tests/replan/test_lexicon.py checks each is absent from wordnet.yaml."""
    raw = _data("colloquial.yaml") or {}
    hand = load_hand_lexicon()
    if not isinstance(raw, dict) or set(raw) - set(hand):
        raise LexiconError("colloquial.yaml: expected a mapping of ontology type names")
    out: dict[str, dict[str, str]] = {}
    owned = {n: name for name, e in hand.items() for n in e.names}
    for name, entries in raw.items():
        if not isinstance(entries, dict) or not all(isinstance(v, str) and v.strip() for v in entries.values()):
            raise LexiconError(f"colloquial.yaml: {name}: expected name: note (what WordNet lacks)")
        words = {normalize_text(k): v.strip() for k, v in entries.items()}
        taken = [w for w in words if owned.get(w, name) != name]
        if taken:
            raise LexiconError(f"colloquial.yaml: {name}: {taken} already name another type")
        out[name] = words
    return out


@cache
def load_hand_lexicon() -> dict[str, TypeEntry]:
    """The hand-written entries of types.yaml alone; raises LexiconError if it and the ontology disagree."""
    raw = _data("types.yaml")
    if not isinstance(raw, dict):
        raise LexiconError("types.yaml: expected a mapping of type name to entry")
    types = set(load_ontology().objects)
    missing, extra = types - set(raw), set(raw) - types
    if missing or extra:
        raise LexiconError(f"types.yaml disagrees with the ontology: missing {sorted(missing)}, extra {sorted(extra)}")
    out: dict[str, TypeEntry] = {}
    for name, entry in raw.items():
        if not isinstance(entry, dict) or set(entry) != {"aliases", "kind", "is_a", "gloss"}:
            raise LexiconError(f"{name}: expected exactly the keys aliases, kind, is_a, gloss")
        kind, gloss = entry["kind"], entry["gloss"]
        if not (isinstance(kind, str) and kind.strip() and isinstance(gloss, str) and gloss.strip()):
            raise LexiconError(f"{name}: kind and gloss must be non-empty strings")
        out[name] = TypeEntry(
            name=name,
            aliases=_phrases(entry["aliases"], f"{name}.aliases"),
            kind=normalize_text(kind),
            is_a=_phrases(entry["is_a"], f"{name}.is_a"),
            gloss=gloss.strip(),
        )
    return out
