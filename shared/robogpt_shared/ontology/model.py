"""Typed access to the ontology files in `data/`."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any


@dataclass(frozen=True, slots=True)
class ObjectInfo:
    """One ALFRED object type and its ALFRED-semantics flags."""

    name: str
    kind: str
    parent_type: str | None
    pickupable: bool
    receptacle: bool
    openable: bool
    toggleable: bool
    sliceable: bool
    heatable: bool
    coolable: bool
    cleanable: bool
    movable_receptacle: bool
    rooms: tuple[str, ...]


@dataclass(frozen=True)
class Ontology:
    objects: dict[str, ObjectInfo]
    receptacle_accepts: dict[str, frozenset[str]]
    openable: frozenset[str]
    scene_object_types: dict[str, list[str]]
    tasks: dict[str, Any]
    env: dict[str, Any]

    def accepts(self, receptacle: str, obj: str) -> bool:
        """Whether ALFRED lets `obj` be put in/on `receptacle` (sliced types follow their parent)."""
        allowed = self.receptacle_accepts.get(receptacle, frozenset())
        if obj in allowed:
            return True
        info = self.objects.get(obj)
        return bool(info and info.parent_type and info.parent_type in allowed)


def _norm(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def _read(name: str) -> dict[str, Any]:
    return json.loads(resources.files("robogpt_shared.ontology").joinpath("data", name).read_text())


@cache
def load_ontology() -> Ontology:
    raw = _read("alfred_objects.json")
    objects = {
        o["name"]: ObjectInfo(
            name=o["name"],
            kind=o["kind"],
            parent_type=o.get("parent_type"),
            pickupable=bool(o["pickupable"]),
            receptacle=bool(o["receptacle"]),
            openable=bool(o["openable"]),
            toggleable=bool(o["toggleable"]),
            sliceable=bool(o["sliceable"]),
            heatable=bool(o["heatable"]),
            coolable=bool(o["coolable"]),
            cleanable=bool(o["cleanable"]),
            movable_receptacle=bool(o["movable_receptacle"]),
            rooms=tuple(o.get("rooms") or ()),
        )
        for o in raw["objects"]
    }
    return Ontology(
        objects=objects,
        receptacle_accepts={k: frozenset(v) for k, v in raw["receptacle_accepts"].items()},
        openable=frozenset(raw["alfred_constant_lists"]["OPENABLE_CLASS_LIST"]),
        scene_object_types={str(k): list(v) for k, v in raw["scene_object_types"].items()},
        tasks=_read("alfred_tasks.json"),
        env=_read("alfred_env.json"),
    )


@cache
def _by_norm() -> dict[str, str]:
    return {_norm(name): name for name in load_ontology().objects}


def canonical_type(name: str) -> str | None:
    """The ontology type for a case/space/punctuation-insensitive name ("sinkbasin" → "SinkBasin")."""
    return _by_norm().get(_norm(name))
