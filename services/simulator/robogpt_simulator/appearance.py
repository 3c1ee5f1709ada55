"""How things look in the built-in renderer: every random choice of the textured appearance, seeded.

Two modes (`Appearance`): `flat`, every object type in one colour fixed by its type (render.type_colour;
the default, what the shipped `learned` perception net was trained on), and `textured`, where an
episode's look is drawn from one appearance seed:

* materials: a base colour and a 32 x 32 procedural tile (plain, noise, stripes, checks) with a scale
  in texels per metre. A type's colours come from a mixture over shared material families
  (`type_families`), so types overlap: a white mug and a white bowl, a steel pot and a steel fridge.
  Movable objects draw one material per instance (keyed by object id); fixed furniture one per type
  and floor plan (all the counters of a kitchen alike); the floor, walls and ceiling one each per
  floor plan.
* light: a directional light (elevation 20-70 degrees, any azimuth), its intensity, the ambient
  share and a colour temperature; shading is a Lambert term per box face (`face_gains`).
* camera: an exposure gain, a vignette and Gaussian sensor noise (a precomputed field, cut at an
  offset fixed by the seed and the pose, so a frame is a function of the world state and the seed
  alone).

Appearance seeds are split in one place (robogpt_shared.appearance: `APPEARANCE_SPLITS`,
`appearance_seed`): training, validation and evaluation seeds are disjoint ranges of the reset's
32-bit seed space.
"""

from __future__ import annotations

import colorsys
import threading
import zlib
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Literal

import numpy as np
from robogpt_shared.appearance import APPEARANCE_SPLITS, Split, appearance_seed, appearance_split

__all__ = ["APPEARANCE_SPLITS", "FLAT", "Appearance", "Split", "appearance_seed", "appearance_split"]

TILE = 32  # texels per tile side (a power of two: texel indices wrap with & (TILE - 1))
WRAP = TILE * 1024  # added before the integer cast so negative coordinates wrap like positive ones

# The seeds' split (train / valid / eval, disjoint) is robogpt_shared.appearance's: the orchestrator
# and perception's training frames pick seeds from it too.
Mode = Literal["flat", "textured"]


@dataclass(frozen=True)
class Appearance:
    mode: Mode = "flat"
    seed: int = 0

    @classmethod
    def textured(cls, seed: int) -> Appearance:
        return cls("textured", seed)


FLAT = Appearance()


# ---- material families ----------------------------------------------------------------------
# (name, mean RGB, per-instance spread, tile kinds with weights, texels per metre range).
# None as the mean: the hue is drawn uniformly (saturation and value from the ranges in _hsv).
@dataclass(frozen=True)
class Family:
    name: str
    mean: tuple[int, int, int] | None
    spread: float
    kinds: tuple[tuple[str, float], ...]
    scale: tuple[float, float] = (40.0, 160.0)


_PLAIN_ISH = (("plain", 0.45), ("noise", 0.3), ("stripes", 0.15), ("checks", 0.1))
_PATTERNED = (("plain", 0.25), ("noise", 0.2), ("stripes", 0.3), ("checks", 0.25))
_GRAIN = (("stripes", 0.6), ("noise", 0.4))
FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("white", (232, 230, 224), 8, _PLAIN_ISH),
    Family("cream", (222, 206, 172), 12, _PLAIN_ISH),
    Family("grey", (160, 160, 158), 18, _PLAIN_ISH),
    Family("black", (48, 48, 52), 10, _PLAIN_ISH),
    Family("steel", (150, 156, 162), 12, (("noise", 0.6), ("stripes", 0.4)), (80.0, 250.0)),
    Family("light_wood", (188, 146, 98), 16, _GRAIN, (30.0, 120.0)),
    Family("dark_wood", (106, 72, 46), 12, _GRAIN, (30.0, 120.0)),
    Family("red", (178, 44, 38), 18, _PATTERNED),
    Family("green", (72, 138, 62), 18, _PATTERNED),
    Family("blue", (52, 82, 158), 18, _PATTERNED),
    Family("yellow", (218, 188, 62), 16, _PATTERNED),
    Family("orange", (214, 118, 44), 16, _PATTERNED),
    Family("pastel", None, 0, _PATTERNED),
    Family("vivid", None, 0, _PATTERNED),
)}
NEUTRAL = ("white", "cream", "grey", "black", "steel")
_COLOURED = tuple(n for n in FAMILIES if n not in NEUTRAL)

# A few types whose look everybody knows; every other type gets a neutral family and two others by hash.
_KNOWN: dict[str, tuple[tuple[str, float], ...]] = {
    "Mug": (("white", 0.4), ("black", 0.2), ("vivid", 0.2), ("pastel", 0.2)),
    "Bowl": (("white", 0.45), ("cream", 0.2), ("pastel", 0.2), ("blue", 0.15)),
    "Cup": (("white", 0.4), ("pastel", 0.3), ("vivid", 0.3)),
    "Plate": (("white", 0.6), ("cream", 0.2), ("pastel", 0.2)),
    "Pot": (("steel", 0.5), ("black", 0.3), ("red", 0.2)),
    "Pan": (("black", 0.5), ("steel", 0.4), ("red", 0.1)),
    "Fridge": (("white", 0.4), ("steel", 0.4), ("black", 0.2)),
    "Microwave": (("white", 0.3), ("steel", 0.3), ("black", 0.4)),
    "CounterTop": (("white", 0.25), ("grey", 0.25), ("black", 0.2), ("light_wood", 0.15), ("cream", 0.15)),
    "Cabinet": (("white", 0.3), ("light_wood", 0.3), ("dark_wood", 0.25), ("grey", 0.15)),
    "Drawer": (("white", 0.3), ("light_wood", 0.3), ("dark_wood", 0.25), ("grey", 0.15)),
    "Apple": (("red", 0.5), ("green", 0.3), ("yellow", 0.2)),
    "Tomato": (("red", 0.7), ("orange", 0.2), ("green", 0.1)),
    "Potato": (("light_wood", 0.5), ("cream", 0.3), ("yellow", 0.2)),
    "Egg": (("white", 0.5), ("cream", 0.5)),
    "Lettuce": (("green", 0.8), ("yellow", 0.2)),
    "Bread": (("light_wood", 0.5), ("cream", 0.3), ("orange", 0.2)),
}


def type_families(obj_type: str) -> tuple[tuple[str, float], ...]:
    """(family, weight) mixture of a type's materials; a sliced type looks like its whole."""
    base = obj_type.removesuffix("Sliced")
    if base in _KNOWN:
        return _KNOWN[base]
    h = zlib.crc32(base.encode())
    neutral = NEUTRAL[h % len(NEUTRAL)]
    first = _COLOURED[(h >> 8) % len(_COLOURED)]
    second = _COLOURED[(h >> 16) % len(_COLOURED)]
    if second == first:
        second = _COLOURED[(_COLOURED.index(first) + 1) % len(_COLOURED)]
    return (neutral, 0.4), (first, 0.3), (second, 0.3)


# ---- drawing materials ----------------------------------------------------------------------
def _rng(*key: int | str) -> np.random.Generator:
    words = [k if isinstance(k, int) else zlib.crc32(k.encode()) for k in key]
    return np.random.default_rng(words)


def _hsv(rng: np.random.Generator, family: str) -> np.ndarray:
    s, v = ((0.15, 0.35), (0.8, 0.95)) if family == "pastel" else ((0.6, 0.95), (0.45, 0.9))
    rgb = colorsys.hsv_to_rgb(rng.random(), rng.uniform(*s), rng.uniform(*v))
    return np.array(rgb) * 255.0


def family_colour(rng: np.random.Generator, family: str) -> np.ndarray:
    """One base colour (RGB, 0-255 float) of a family."""
    f = FAMILIES[family]
    if f.mean is None:
        return _hsv(rng, family)
    colour = np.array(f.mean, dtype=np.float64) * rng.uniform(0.88, 1.12) + rng.normal(0.0, f.spread, 3)
    return np.clip(colour, 0.0, 255.0)


def _choose(rng: np.random.Generator, options: tuple[tuple[str, float], ...]) -> str:
    weights = np.array([w for _, w in options])
    return options[int(rng.choice(len(options), p=weights / weights.sum()))][0]


def _pattern(rng: np.random.Generator, kind: str) -> np.ndarray:
    """(TILE, TILE) mix factor in [0, 1] between a material's base and second colour; tiles seamlessly."""
    if kind == "plain":
        return np.zeros((TILE, TILE))
    if kind == "noise":
        cells = int(rng.choice([4, 8, 16]))
        coarse = rng.random((cells, cells))
        fine = np.kron(coarse, np.ones((TILE // cells, TILE // cells)))
        return 0.7 * fine + 0.3 * rng.random((TILE, TILE))
    period = int(rng.choice([4, 8, 16]))
    idx = np.arange(TILE)
    if kind == "stripes":
        band = ((idx // (period // 2)) % 2).astype(np.float64)
        band = band[:, None] * np.ones(TILE) if rng.random() < 0.5 else np.ones(TILE)[:, None] * band
        return band
    checks = ((idx[:, None] // (period // 2) + idx[None, :] // (period // 2)) % 2).astype(np.float64)
    return checks


@dataclass(frozen=True)
class Material:
    family: str
    kind: str
    colour: np.ndarray  # (3,) base RGB
    tile: np.ndarray  # (TILE, TILE, 3) uint8 albedo
    scale: float  # texels per metre


def draw_material(rng: np.random.Generator, families: tuple[tuple[str, float], ...],
                  scale: tuple[float, float] | None = None) -> Material:
    family = _choose(rng, families)
    f = FAMILIES[family]
    kind = _choose(rng, f.kinds)
    base = family_colour(rng, family)
    if kind in ("stripes", "checks") and rng.random() < 0.5:
        second = family_colour(rng, _choose(rng, tuple((n, 1.0) for n in FAMILIES)))
    else:
        second = np.clip(base * rng.uniform(0.55, 0.85), 0.0, 255.0)
    mix = _pattern(rng, kind)[..., None]
    grain = rng.normal(0.0, 3.0, (TILE, TILE, 3))
    tile = np.clip(base * (1.0 - mix) + second * mix + grain, 0.0, 255.0).astype(np.uint8)
    lo, hi = scale or f.scale
    return Material(family, kind, base, tile, float(np.exp(rng.uniform(np.log(lo), np.log(hi)))))


_FLOORS = (("light_wood", 0.3), ("dark_wood", 0.2), ("white", 0.15), ("grey", 0.15), ("cream", 0.1), ("black", 0.1))
_WALLS = (("white", 0.35), ("cream", 0.25), ("grey", 0.15), ("pastel", 0.25))


# ---- light and camera -----------------------------------------------------------------------
@dataclass(frozen=True)
class Light:
    direction: np.ndarray  # (3,) unit vector towards the light
    intensity: float
    ambient: float  # share of the light that reaches every face
    tint: np.ndarray  # (3,) colour of the light, mean 1


def draw_light(rng: np.random.Generator) -> Light:
    elevation = np.radians(rng.uniform(20.0, 70.0))
    azimuth = rng.uniform(0.0, 2 * np.pi)
    direction = np.array([np.cos(elevation) * np.sin(azimuth), np.sin(elevation), np.cos(elevation) * np.cos(azimuth)])
    warmth = rng.uniform(-0.12, 0.12)  # > 0 warm (tungsten), < 0 cool (daylight)
    tint = np.array([1.0 + warmth, 1.0, 1.0 - warmth])
    return Light(direction, float(rng.uniform(0.8, 1.2)), float(rng.uniform(0.3, 0.55)), tint / tint.mean())


# face codes: 2 * axis + (ray direction positive along the axis); the visible face's normal is
# then -sign(direction) along that axis
FACE_NORMALS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def face_gains(light: Light, exposure: float) -> np.ndarray:
    """(6, 3) RGB gain of each face code: exposure x intensity x (ambient + (1 - ambient) Lambert) x tint."""
    lambert = np.maximum(FACE_NORMALS @ light.direction, 0.0)
    shade = light.ambient + (1.0 - light.ambient) * lambert
    return (exposure * light.intensity * shade)[:, None] * light.tint[None, :]


# ---- one episode's look ---------------------------------------------------------------------
ROOM_FLOOR, ROOM_WALL, ROOM_CEILING = "room:floor", "room:wall", "room:ceiling"


@dataclass
class Look:
    """The textured look of one appearance seed on one floor plan: materials (drawn on first use,
    each from its own key, so the order objects are met in changes nothing), light and camera."""

    seed: int
    floor_plan: str
    light: Light
    exposure: float
    noise_sigma: float
    vignette: float
    # per material and face code, the lit tile packed as RGBA uint32: texel (m, code, v, u) at
    # ((m * 6 + code) * TILE + v) * TILE + u, so the colour pass is one 1-D gather
    lit: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint32))
    scales: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.float32))  # (M,) texels per metre
    index: dict[str, int] = field(default_factory=dict)  # material key -> row of `scales`
    materials: list[Material] = field(default_factory=list)
    gains: np.ndarray = field(init=False)  # (6, 3) per face code (face_gains)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    vignettes: dict[tuple[int, int], np.ndarray] = field(default_factory=dict, repr=False)  # (H, W, 1) per size

    def __post_init__(self) -> None:
        self.gains = face_gains(self.light, self.exposure).astype(np.float32)

    def material_key(self, object_id: str, object_type: str, fixed: bool) -> str:
        return f"type:{object_type}" if fixed else f"id:{object_id}"

    def material(self, key: str, object_type: str | None = None) -> int:
        """Row of the material under `key` (drawn now if new)."""
        row = self.index.get(key)
        if row is not None:
            return row
        with self._lock:
            if key in self.index:
                return self.index[key]
            rng = _rng(self.seed, self.floor_plan, key) if not key.startswith("id:") else _rng(self.seed, key)
            if key == ROOM_FLOOR:
                mat = draw_material(rng, _FLOORS, (12.0, 60.0))
            elif key == ROOM_WALL:
                mat = draw_material(rng, _WALLS, (15.0, 50.0))
            elif key == ROOM_CEILING:
                mat = draw_material(rng, (("white", 0.8), ("cream", 0.2)), (10.0, 30.0))
            else:
                assert object_type is not None
                mat = draw_material(rng, type_families(object_type))
            self.materials.append(mat)
            row = len(self.materials) - 1
            lit = np.clip(mat.tile[None].astype(np.float32) * self.gains[:, None, None, :] + 0.5, 0.0, 255.0)
            rgba = np.concatenate([lit.astype(np.uint8), np.zeros((6, TILE, TILE, 1), dtype=np.uint8)], axis=-1)
            size = 6 * TILE * TILE
            if len(self.lit) < (row + 1) * size:  # grow by doubling; a frame being shaded keeps the old array
                grown = np.zeros(max(2 * len(self.lit), 16 * size), dtype=np.uint32)
                grown[:len(self.lit)] = self.lit
                self.lit = grown
                self.scales = np.concatenate([self.scales, np.zeros(len(grown) // size - len(self.scales),
                                                                    dtype=np.float32)])
            self.lit[row * size:(row + 1) * size] = rgba.view(np.uint32).ravel()
            self.scales[row] = mat.scale
            self.index[key] = row
            return row


NOISE_PAD = 64  # the noise field is this much larger than the frame; a frame cuts it at a pose's offset


@lru_cache(maxsize=8)
def unit_noise(height: int, width: int) -> np.ndarray:
    """(height + NOISE_PAD, width + NOISE_PAD, 3) float32 standard normal sensor noise, one field
    for every look (a look scales it by its noise_sigma and cuts it at its own offsets)."""
    shape = (height + NOISE_PAD, width + NOISE_PAD, 3)
    noise = np.random.default_rng(22).standard_normal(shape, dtype=np.float32)
    noise.setflags(write=False)
    return noise


def new_look(seed: int, floor_plan: str) -> Look:
    rng = _rng(seed, "light")
    light = draw_light(rng)
    return Look(seed, floor_plan, light, exposure=float(np.exp(rng.uniform(np.log(0.75), np.log(1.3)))),
                noise_sigma=float(rng.uniform(1.5, 6.0)), vignette=float(rng.uniform(0.0, 0.3)))


_LOOKS: OrderedDict[tuple[int, str], Look] = OrderedDict()
_LOOKS_LOCK = threading.Lock()


def look_for(seed: int, floor_plan: str) -> Look:
    """The cached look of a seed on a floor plan (the 32 most recent are kept, a few MB each)."""
    key = (seed, floor_plan)
    with _LOOKS_LOCK:
        look = _LOOKS.get(key)
        if look is None:
            look = _LOOKS[key] = new_look(seed, floor_plan)
            while len(_LOOKS) > 32:
                _LOOKS.popitem(last=False)
        else:
            _LOOKS.move_to_end(key)
        return look
