"""Words for ALFRED object types: every type's own name split into words, plus common aliases.

`mentions(text)` finds the object types a phrase names, longest phrase first, with their position
("put the apple slice in the fridge" → AppleSliced@8, Fridge@28). Slices ("slice of apple",
"sliced apple", "piece of bread") map to the sliced type.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from robogpt_shared.ontology import load_ontology

from robogpt_planner.type_names import words

ALIASES: dict[str, list[str]] = {
    "Fridge": ["refrigerator", "fridge", "freezer", "icebox", "cooler"],
    "GarbageCan": ["trash can", "trash", "garbage", "garbage bin", "bin", "waste basket", "wastebasket",
                   "trash bin", "recycling bin", "rubbish bin", "dustbin"],
    "CounterTop": ["counter", "countertop", "kitchen counter", "counter top", "island", "kitchen island"],
    "DiningTable": ["table", "dining table", "kitchen table", "dinner table"],
    "SinkBasin": ["sink", "basin", "kitchen sink", "sink basin", "washbasin"],
    "BathtubBasin": ["tub", "bathtub", "bath tub", "bath"],
    "SideTable": ["side table", "end table", "nightstand", "night stand", "bedside table"],
    "Dresser": ["dresser", "chest of drawers", "bureau"],
    "Sofa": ["couch", "sofa", "loveseat", "settee"],
    "ArmChair": ["armchair", "arm chair"],
    "Television": ["tv", "television"],
    "RemoteControl": ["remote", "remote control", "controller", "tv remote"],
    "KeyChain": ["keys", "key", "keychain", "key chain", "set of keys"],
    "CellPhone": ["phone", "cell phone", "cellphone", "mobile phone", "smartphone"],
    "Laptop": ["laptop", "computer", "notebook computer"],
    "CD": ["cd", "disc", "disk", "compact disc", "dvd"],
    "Knife": ["knife", "kitchen knife", "bread knife"],
    "ButterKnife": ["butter knife"],
    "SoapBar": ["soap", "bar of soap", "soap bar"],
    "SoapBottle": ["soap bottle", "soap dispenser", "bottle of soap", "liquid soap"],
    "Mug": ["mug", "coffee mug", "coffee cup"],
    "Cup": ["cup", "glass", "drinking glass"],
    "WineBottle": ["wine", "wine bottle", "bottle of wine"],
    "Glassbottle": ["glass bottle"],
    "Pan": ["pan", "skillet", "frying pan", "fry pan"],
    "Pot": ["pot", "saucepan", "cooking pot"],
    "Cloth": ["cloth", "rag", "washcloth"],
    "DeskLamp": ["desk lamp", "lamp", "table lamp", "light"],
    "FloorLamp": ["floor lamp", "standing lamp", "tall lamp"],
    "StoveBurner": ["stove", "burner", "stove burner", "stovetop", "cooktop", "oven"],
    "StoveKnob": ["stove knob", "knob", "burner knob"],
    "Faucet": ["faucet", "tap", "water"],
    "Cabinet": ["cabinet", "cupboard"],
    "Shelf": ["shelf", "shelves", "bookshelf"],
    "Box": ["box", "cardboard box"],
    "Plate": ["plate", "dish"],
    "Bread": ["bread", "loaf", "loaf of bread"],
    "Lettuce": ["lettuce", "cabbage", "head of lettuce"],
    "PepperShaker": ["pepper shaker", "pepper", "pepper mill"],
    "SaltShaker": ["salt shaker", "salt"],
    "Kettle": ["kettle", "tea kettle", "teapot"],
    "Newspaper": ["newspaper", "paper"],
    "CreditCard": ["credit card", "card"],
    "TissueBox": ["tissue box", "tissues", "box of tissues"],
    "HousePlant": ["plant", "house plant", "houseplant"],
    "DishSponge": ["sponge", "dish sponge"],
    "AlarmClock": ["alarm clock", "clock"],
    "BaseballBat": ["baseball bat", "bat"],
    "BasketBall": ["basketball", "basket ball", "ball"],
    "TennisRacket": ["tennis racket", "racket", "racquet"],
    "TeddyBear": ["teddy bear", "teddy", "stuffed bear"],
    "ToiletPaper": ["toilet paper", "roll of toilet paper"],
    "ToiletPaperHanger": ["toilet paper hanger", "toilet paper holder"],
    "HandTowel": ["hand towel"],
    "HandTowelHolder": ["hand towel holder", "towel ring"],
    "Towel": ["towel", "bath towel"],
    "TowelHolder": ["towel holder", "towel rack", "towel bar"],
    "TVStand": ["tv stand", "entertainment center", "tv cabinet"],
    "Egg": ["egg"],
    "LaundryHamper": ["laundry hamper", "hamper", "laundry basket"],
    "CoffeeMachine": ["coffee machine", "coffee maker"],
    "Spoon": ["spoon"],
    "Ladle": ["ladle"],
    "Cart": ["cart", "rack"],
    "Watch": ["watch", "wristwatch"],
    "Statue": ["statue", "figurine", "sculpture"],
    "Pencil": ["pencil"],
    "Pen": ["pen"],
    "Book": ["book"],
    "Pillow": ["pillow", "cushion"],
    "Bowl": ["bowl"],
}
SLICE_FORMS = ("{} slice", "{} sliced", "slice of {}", "sliced {}", "piece of {}", "{} piece", "cut {}", "wedge of {}")


@dataclass(frozen=True)
class Mention:
    type: str
    start: int
    end: int


def _plural(term: str) -> list[str]:
    if term.endswith(("s", "x", "ch", "sh")):
        return [term, term + "es"]
    if term.endswith("y") and term[-2:-1] not in "aeiou":
        return [term, term[:-1] + "ies"]
    if term.endswith("fe"):
        return [term, term[:-2] + "ves"]
    if term.endswith("o"):  # tomatoes, potatoes (and the plain -s form)
        return [term, term + "es", term + "s"]
    return [term, term + "s"]


@cache
def phrase_table() -> dict[str, str]:
    """phrase (lower case, singular and plural) → type."""
    ont = load_ontology()
    table: dict[str, str] = {}
    for name in ont.objects:
        if name.endswith("Sliced"):
            continue
        for form in _plural(words(name)):
            table.setdefault(form, name)
    for name, aliases in ALIASES.items():  # aliases win over other types' own names ("sink" → SinkBasin)
        for term in aliases:
            for form in _plural(term):
                table[form] = name
    for name, info in ont.objects.items():
        if name.endswith("Sliced") and info.parent_type:
            base_terms = [words(info.parent_type)] + ALIASES.get(info.parent_type, [])
            for term in base_terms:
                for pattern in SLICE_FORMS:
                    for form in _plural(pattern.format(term)):
                        table[form] = name
                table[pattern.format(term) + "s"] = name
    return table


@cache
def _pattern() -> re.Pattern[str]:
    phrases = sorted(phrase_table(), key=len, reverse=True)
    return re.compile(r"\b(?:" + "|".join(re.escape(p) for p in phrases) + r")\b")


def normalize(text: str) -> str:
    """Lower case words: CamelCase split ("AppleSliced" → "apple sliced"), punctuation to spaces."""
    text = re.sub(r"(?<=[a-z])(?=[A-Z])", " ", text.replace("\u2019", "'")).lower()
    return " ".join(re.sub(r"[^a-z0-9' ]+", " ", text).split())


def mentions(text: str) -> list[Mention]:
    """The types named in `text` (already `normalize`d), left to right, longest phrase wins."""
    table = phrase_table()
    return [Mention(table[m.group(0)], m.start(), m.end()) for m in _pattern().finditer(text)]
