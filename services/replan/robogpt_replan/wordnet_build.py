"""Build `data/wordnet.yaml`: the names WordNet 3.0 gives each ontology type (run once, committed).

    python -m robogpt_replan.wordnet_build [--dict /usr/share/wordnet] [--out .../data/wordnet.yaml]

Reads a WordNet 3.0 database folder (Debian's `wordnet-base` package installs one at
/usr/share/wordnet; it is needed only to rebuild, never at run time). For each of the 118 types:

- the sense: the first noun sense of the type's split name ("coffee table"), else of its aliases in
  types.yaml in order, that WordNet files under artifacts, food or plants (lexicographer files
  06, 13, 20): so "Pan" is the cooking pan, not a Greek god, and "Pot" the vessel, not marijuana;
  the ten types whose name finds another sense name their synset in SENSE below, with the reason,
  and ALSO adds a second synset where WordNet files the type's everyday names under another sense
  (Toilet: the fixture, and the room whose names, lav and john, English gives the fixture too);
- `synonyms`: the lemmas of that synset (refrigerator: icebox; toilet: loo, john, lavatory, ...);
- `hyponyms`: its direct hyponyms, each synset's lemmas together (pen: [ballpoint, ballpoint pen,
  ballpen, biro], ...), so the lexicon can take a kind whole when one of its names is the type's;
- `hypernyms`: the lemmas of its direct hypernyms (pot: cooking utensil, cookware); `broader`: those
  of theirs (pot: kitchen utensil, container).

WordNet 3.0 Copyright 2006 by Princeton University; its licence is in data/LICENSE-WordNet.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import yaml

from robogpt_replan.lexicon import load_hand_lexicon, split_name

HOUSEHOLD_FILES = {6, 13, 20}  # noun.artifact, noun.food, noun.plant
# type -> the synset meant, where the rule above finds another sense (read from WordNet's glosses)
SENSE = {
    "Plate": 3959485,  # "dish on which food is served"; the first artifact sense is home plate
    "Television": 4405907,  # the receiver (tv set, telly); "television" first means the system
    "SprayBottle": 2754103,  # atomizer, sprayer; "spray" first means a flower arrangement
    "StoveBurner": 2923331,  # "the heating elements of a stove"; the first is any fuel burner
    "Cloth": 4554523,  # washcloth, washrag, flannel; "cloth" is fabric in general
    "TissueBox": 14864259,  # facial tissue (a substance in WordNet, so the rule skips it)
    "ToiletPaper": 15075141,  # toilet tissue, bathroom tissue: a substance in WordNet too
    "Book": 2870092,  # the physical volume; the first sense is the written work
    "Newspaper": 3822171,  # the physical paper; the first is the publication
    "HousePlant": 13083023,  # houseplant (one word in WordNet), so the rule fell to "plant": a factory
    "Toilet": 4446521,  # the plumbing fixture (commode, potty); the first artifact sense is the room
}
# type -> further synsets whose names, kinds and hypernyms join the sense's, with the reason
ALSO = {
    "Toilet": [4446276],  # the room, which English names as the fixture: WordNet files lav, john, privy there
    "Bowl": [2880940],  # the dish for serving food, whose kinds are the cereal, mixing and soup bowls; the
                        # first artifact sense is the vessel in general (fishbowl, toilet bowl)
}
DEFAULT_DICT = Path("/usr/share/wordnet")
OUT = Path(__file__).parent / "data" / "wordnet.yaml"


@dataclass
class Synset:
    offset: int
    lex_file: int
    lemmas: list[str]
    pointers: list[tuple[str, int]]  # (symbol, offset) to other noun synsets


def _lemma(word: str) -> str:
    return word.replace("_", " ").lower().split("(")[0].strip()


class WordNet:
    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.index: dict[str, list[int]] = {}
        for line in (folder / "index.noun").read_text(encoding="latin-1").splitlines():
            if line.startswith(" "):
                continue
            parts = line.split()
            lemma, n_synsets, n_ptrs = parts[0], int(parts[2]), int(parts[3])
            self.index[lemma] = [int(x) for x in parts[6 + n_ptrs:6 + n_ptrs + n_synsets]]
        self._data = (folder / "data.noun").read_bytes()

    def synset(self, offset: int) -> Synset:
        end = self._data.index(b"\n", offset)
        fields = self._data[offset:end].decode("latin-1").split(" | ")[0].split()
        lex_file, n_words = int(fields[1]), int(fields[3], 16)
        words = [_lemma(fields[4 + 2 * i]) for i in range(n_words)]
        at = 4 + 2 * n_words
        n_ptrs = int(fields[at])
        pointers = []
        for i in range(n_ptrs):
            symbol, target, pos = fields[at + 1 + 4 * i:at + 4 + 4 * i]
            if pos == "n":
                pointers.append((symbol, int(target)))
        return Synset(offset, lex_file, list(dict.fromkeys(words)), pointers)

    def household_sense(self, words: list[str]) -> Synset | None:
        for word in words:
            for offset in self.index.get(word.replace(" ", "_").lower(), []):
                synset = self.synset(offset)
                if synset.lex_file in HOUSEHOLD_FILES:
                    return synset
        return None

    def related(self, synset: Synset, symbol: str, depth: int = 1) -> list[str]:
        out: list[str] = []
        frontier = [synset]
        for _ in range(depth):
            frontier = [self.synset(o) for s in frontier for sym, o in s.pointers if sym == symbol]
            out += [lemma for s in frontier for lemma in s.lemmas]
        return list(dict.fromkeys(out))


def build(folder: Path) -> dict[str, dict]:
    wn = WordNet(folder)
    out: dict[str, dict] = {}
    for name, entry in load_hand_lexicon().items():
        synset = wn.synset(SENSE[name]) if name in SENSE else wn.household_sense([split_name(name), *entry.aliases])
        if synset is None:
            continue
        senses = [synset, *(wn.synset(o) for o in ALSO.get(name, []))]
        kinds = [wn.synset(o).lemmas for s in senses for sym, o in s.pointers if sym == "~"]
        hypernyms = list(dict.fromkeys(x for s in senses for x in wn.related(s, "@")))
        broader = [x for s in senses for x in wn.related(s, "@", depth=2)]
        out[name] = {"sense": " + ".join(f"{s.offset:08d} {s.lemmas[0]}" for s in senses),
                     "synonyms": list(dict.fromkeys(x for s in senses for x in s.lemmas)),
                     "hyponyms": kinds, "hypernyms": hypernyms,
                     "broader": [x for x in dict.fromkeys(broader) if x not in hypernyms]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dict", type=Path, default=DEFAULT_DICT)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    table = build(args.dict)
    header = ("# Generated by `python -m robogpt_replan.wordnet_build` from WordNet 3.0 (Debian wordnet-base).\n"
              "# WordNet 3.0 Copyright 2006 by Princeton University. All rights reserved. See LICENSE-WordNet.\n")
    args.out.write_text(header + yaml.safe_dump(table, sort_keys=True, allow_unicode=True, width=120))
    print(f"wrote {args.out}: {len(table)} of {len(load_hand_lexicon())} types have a WordNet sense")


if __name__ == "__main__":
    main()
