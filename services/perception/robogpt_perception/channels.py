"""Which object types get a map channel (the paper's C, chosen per episode).

Every large object type gets one: a type that cannot be picked up (furniture, appliances, fixed
receptacles), restricted to the types of the episode's floor plan when it is known. Small
(pickupable) types get one only when they matter: the goal's targets, Re-Plan's candidates, and
their relatives, so that "find a glass bottle" also maps WineBottle, SoapBottle, SprayBottle.

Relatives share a head noun: the last camel-case word of the name ("WineBottle" -> "bottle"); for
a one-word name, the longest head noun of another type (5+ letters) that ends it
("Glassbottle" -> "bottle"), else the word itself ("Glassbottle" and "WineBottle" share "bottle"); a sliced
type (AppleSliced) is a relative of its parent (Apple) and back.
"""

from __future__ import annotations

import re
from functools import cache

from robogpt_shared.contracts.perception import MAP_CHANNEL_EXPLORED, MAP_CHANNEL_OBSTACLE, UnknownObjectType
from robogpt_shared.ontology.model import canonical_type, load_ontology

BASE_CHANNELS = (MAP_CHANNEL_OBSTACLE, MAP_CHANNEL_EXPLORED)


def is_large(object_type: str) -> bool:
    info = load_ontology().objects.get(object_type)
    return info is not None and not info.pickupable


def _words(name: str) -> list[str]:
    return re.findall(r"[A-Z]+(?![a-z])|[A-Z][a-z]*|[a-z]+|\d+", name) or [name]


@cache
def _heads() -> frozenset[str]:
    return frozenset(_words(name)[-1].lower() for name in load_ontology().objects)


def head_noun(object_type: str) -> str:
    info = load_ontology().objects.get(object_type)
    if info is not None and info.parent_type:
        object_type = info.parent_type
    words = _words(object_type)
    if len(words) > 1:
        return words[-1].lower()
    lower = object_type.lower()
    matches = [h for h in _heads() if len(h) >= 5 and lower.endswith(h) and h != lower]
    return max(matches, key=len) if matches else lower


def relatives(object_type: str) -> list[str]:
    """The type itself and every ontology type with the same head noun (sorted)."""
    head = head_noun(object_type)
    return sorted({object_type} | {name for name in load_ontology().objects if head_noun(name) == head})


def canonical_or_raise(name: str) -> str:
    found = canonical_type(name)
    if found is None:
        raise UnknownObjectType(f"{name!r} is not an ALFRED object type", detail={"object_type": name})
    return found


def scene_types(scene: str | None) -> list[str] | None:
    if scene is None:
        return None
    number = re.sub(r"^floorplan", "", scene.strip().lower())
    types = load_ontology().scene_object_types.get(number)
    if types is None:
        raise UnknownObjectType(f"unknown floor plan {scene!r}", detail={"scene": scene}, code="unknown_scene")
    return types


def choose_channels(targets: list[str], candidates: list[str], scene: str | None) -> list[str]:
    """BASE_CHANNELS followed by the object channels, large types first, each group sorted."""
    ontology = load_ontology()
    in_scene = scene_types(scene)
    pool = [t for t in (in_scene if in_scene is not None else ontology.objects) if t in ontology.objects]
    large = sorted(t for t in pool if is_large(t))
    small: set[str] = set()
    for name in [*targets, *candidates]:
        small.update(relatives(canonical_or_raise(name)))
    return [*BASE_CHANNELS, *large, *sorted(small - set(large))]
