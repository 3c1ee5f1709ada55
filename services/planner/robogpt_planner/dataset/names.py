"""How people name the ontology types: surface forms used by the instruction templates.

The first form of each type is its plain name (the camel-case type split into words); the others
are synonyms a person might use. Types not listed here get only the plain name.
"""

from __future__ import annotations

import random
import re

SYNONYMS: dict[str, tuple[str, ...]] = {
    "AlarmClock": ("clock", "alarm", "digital clock"),
    "BaseballBat": ("bat", "baseball bat"),
    "BasketBall": ("basketball", "ball"),
    "Book": ("novel", "hardcover book"),
    "ButterKnife": ("butter knife", "table knife"),
    "CD": ("disc", "compact disc", "cd"),
    "CellPhone": ("phone", "cell phone", "mobile phone", "smartphone"),
    "Cloth": ("rag", "washcloth", "cleaning cloth"),
    "CreditCard": ("card", "credit card", "bank card"),
    "Cup": ("glass", "drinking cup"),
    "DishSponge": ("sponge", "dish sponge", "kitchen sponge"),
    "Glassbottle": ("glass bottle", "bottle"),
    "HandTowel": ("hand towel", "small towel"),
    "KeyChain": ("keys", "key ring", "set of keys", "key chain"),
    "Laptop": ("laptop computer", "notebook computer"),
    "Lettuce": ("head of lettuce", "lettuce"),
    "Mug": ("coffee mug", "cup of coffee", "mug"),
    "Newspaper": ("paper", "news paper"),
    "Pan": ("frying pan", "skillet", "pan"),
    "PaperTowelRoll": ("roll of paper towels", "paper towels"),
    "PepperShaker": ("pepper shaker", "pepper", "pepper grinder"),
    "Plate": ("dish", "plate"),
    "Pot": ("cooking pot", "saucepan", "pot"),
    "RemoteControl": ("remote", "tv remote", "remote control", "controller"),
    "SaltShaker": ("salt shaker", "salt"),
    "SoapBar": ("bar of soap", "soap", "soap bar"),
    "SoapBottle": ("soap bottle", "bottle of soap", "soap dispenser", "liquid soap"),
    "SprayBottle": ("spray bottle", "spray", "cleaning spray"),
    "Statue": ("figurine", "sculpture", "statue"),
    "TeddyBear": ("teddy", "stuffed bear", "teddy bear"),
    "TennisRacket": ("racket", "tennis racquet"),
    "TissueBox": ("box of tissues", "tissues", "tissue box"),
    "ToiletPaper": ("toilet paper", "roll of toilet paper", "toilet roll"),
    "ToiletPaperRoll": ("empty toilet paper roll", "toilet paper tube"),
    "Vase": ("flower vase", "vase"),
    "Watch": ("wristwatch", "watch"),
    "WateringCan": ("watering can", "watering pot"),
    "WineBottle": ("bottle of wine", "wine bottle", "wine"),
    "AppleSliced": ("apple slice", "slice of apple", "piece of apple"),
    "BreadSliced": ("slice of bread", "bread slice", "piece of bread", "toast"),
    "LettuceSliced": ("lettuce slice", "piece of lettuce", "slice of lettuce"),
    "PotatoSliced": ("potato slice", "slice of potato", "piece of potato"),
    "TomatoSliced": ("tomato slice", "slice of tomato", "piece of tomato"),
    # receptacles and fixtures
    "ArmChair": ("armchair", "arm chair", "chair", "recliner"),
    "BathtubBasin": ("bathtub", "tub", "bath"),
    "Bed": ("bed", "mattress"),
    "Cabinet": ("cupboard", "cabinet", "cabinets"),
    "Cart": ("cart", "trolley", "rolling cart"),
    "CoffeeMachine": ("coffee maker", "coffee machine", "espresso machine"),
    "CoffeeTable": ("coffee table", "low table"),
    "CounterTop": ("counter", "countertop", "kitchen counter", "counter top"),
    "Desk": ("desk", "writing desk", "work desk"),
    "DiningTable": ("table", "dining table", "kitchen table", "dinner table"),
    "Drawer": ("drawer", "dresser drawer", "desk drawer"),
    "Dresser": ("dresser", "chest of drawers", "bureau"),
    "Fridge": ("refrigerator", "fridge", "freezer"),
    "GarbageCan": ("trash can", "garbage can", "bin", "trash", "waste basket", "garbage bin", "rubbish bin"),
    "HandTowelHolder": ("towel ring", "hand towel holder"),
    "LaundryHamper": ("hamper", "laundry basket", "laundry hamper"),
    "Microwave": ("microwave", "microwave oven"),
    "Ottoman": ("ottoman", "footstool", "foot rest"),
    "Safe": ("safe", "lock box", "strongbox"),
    "Shelf": ("shelf", "shelves", "bookshelf", "shelving unit"),
    "SideTable": ("side table", "nightstand", "end table", "bedside table", "night stand"),
    "SinkBasin": ("sink", "kitchen sink", "basin", "sink basin"),
    "Sofa": ("couch", "sofa", "settee"),
    "StoveBurner": ("stove", "burner", "stove top", "cooktop"),
    "TVStand": ("tv stand", "tv table", "television stand", "entertainment center"),
    "Toaster": ("toaster",),
    "Toilet": ("toilet", "toilet tank", "commode"),
    "ToiletPaperHanger": ("toilet paper holder", "toilet paper hanger"),
    "TowelHolder": ("towel rack", "towel bar", "towel holder"),
    "DeskLamp": ("desk lamp", "table lamp", "lamp", "reading lamp"),
    "FloorLamp": ("floor lamp", "standing lamp", "tall lamp", "lamp"),
    "Box": ("box", "cardboard box", "carton"),
}

_IRREGULAR = {
    "knife": "knives", "butter knife": "butter knives", "table knife": "table knives",
    "shelf": "shelves", "set of keys": "sets of keys", "keys": "sets of keys", "head of lettuce": "heads of lettuce",
    "glass": "glasses", "dish": "dishes", "box": "boxes", "watch": "watches", "wristwatch": "wristwatches",
    "bar of soap": "bars of soap", "bottle of wine": "bottles of wine", "roll of toilet paper": "rolls of toilet paper",
    "cup of coffee": "cups of coffee", "tomato": "tomatoes", "potato": "potatoes", "slice of apple": "slices of apple",
    "slice of bread": "slices of bread", "piece of bread": "pieces of bread", "toast": "slices of toast",
    "bottle of soap": "bottles of soap", "box of tissues": "boxes of tissues", "tissues": "boxes of tissues",
    "salt": "salt shakers", "pepper": "pepper shakers", "paper": "newspapers", "spray": "spray bottles",
    "soap": "bars of soap", "lettuce": "heads of lettuce", "wine": "bottles of wine", "bread": "loaves of bread",
}


def plain_name(type_name: str) -> str:
    """"KeyChain" → "key chain", "CD" → "cd", "TVStand" → "tv stand"."""
    words = re.findall(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+", type_name)
    return " ".join(w.lower() for w in words)


def names(type_name: str) -> tuple[str, ...]:
    extra = SYNONYMS.get(type_name, ())
    if type_name.endswith("Sliced"):  # "apple sliced" is nobody's word
        return extra
    plain = plain_name(type_name)
    return (plain, *[e for e in extra if e != plain])


def say(type_name: str, rng: random.Random, plain_share: float = 0.4) -> str:
    """One surface form: the plain name with probability `plain_share`, else a synonym."""
    options = names(type_name)
    if len(options) == 1 or rng.random() < plain_share:
        return options[0]
    return rng.choice(options[1:])


def plural(noun: str) -> str:
    if noun in _IRREGULAR:
        return _IRREGULAR[noun]
    if noun.endswith(("s", "x", "ch", "sh")):
        return noun + "es"
    if noun.endswith("y") and noun[-2:-1] not in "aeiou":
        return noun[:-1] + "ies"
    return noun + "s"


def article(noun: str, rng: random.Random) -> str:
    """"the", "a" or "an" before a noun."""
    if rng.random() < 0.5:
        return "the"
    return "an" if noun[:1] in "aeiou" else "a"
