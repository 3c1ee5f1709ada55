"""What the ontology types are called: the words of a type name, and the synonyms people use.

Two spellings of a type in words, kept apart on purpose (each is what its users were built and
measured with):

- `words(type)`: the camel case split at each lower → upper step, a sliced type as "... slice"
  ("SinkBasin" → "sink basin", "AppleSliced" → "apple slice", "TVStand" → "tvstand"). The Match
  stage's lexicon and embeddings and the subgoal text of a plan (`subgoal_text.py`) use it.
- `plain_name(type)`: acronyms split off too ("TVStand" → "tv stand", "CD" → "cd"); with
  `SYNONYMS`, `names(type)` gives every surface form a person might use, the plain name first.
  The robo backend's object check, the robo network's type-name table, and the training
  templates (`training/dataset/`) use it.

Runtime code; training imports it (the runtime never imports `robogpt_planner.training`).
"""

from __future__ import annotations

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


def words(type_name: str) -> str:
    """"SinkBasin" → "sink basin", "AppleSliced" → "apple slice", "CD" → "cd"."""
    if type_name.endswith("Sliced"):
        return f"{words(type_name[: -len('Sliced')])} slice"
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", type_name).lower()


def plain_name(type_name: str) -> str:
    """"KeyChain" → "key chain", "CD" → "cd", "TVStand" → "tv stand"."""
    words = re.findall(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+", type_name)
    return " ".join(w.lower() for w in words)


def names(type_name: str) -> tuple[str, ...]:
    """The plain name, then the synonyms; a sliced type has only its synonyms."""
    extra = SYNONYMS.get(type_name, ())
    if type_name.endswith("Sliced"):  # "apple sliced" is nobody's word
        return extra
    plain = plain_name(type_name)
    return (plain, *[e for e in extra if e != plain])
