"""Object ids as AI2-THOR 2.1 writes them, and the axis-aligned boxes the simulator uses as geometry.

AI2-THOR 2.1 names an object `Type|x|y|z` from its position, each coordinate written with C#'s
"+00.00;-00.00;00.00" pattern: rounded half away from zero to 2 decimals, a sign, two integer digits;
a negative value that rounds to zero is written "00.00" (exact 0 is "+00.00"). Slices append
`|<Type>Sliced_<i>` to their parent's id, basins `|SinkBasin` / `|BathtubBasin` to the sink's.

ALFRED records positions (object poses, receptacle ids) but no extents, so each type gets a nominal
size (width across the agent's approach direction, height, depth along it; metres) and an anchor:
where the recorded y sits on the box (bottom for movable objects and floor furniture, top for counter
tops, centre for wall units, drawers, basins, fixtures). Big receptacles are turned to face the pose
from which ALFRED's expert interacts with them (layouts' openable.json), so every box is axis-aligned.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import ROUND_HALF_UP, Decimal

Vec3 = tuple[float, float, float]


def fmt_coord(value: float) -> str:
    rounded = Decimal(repr(float(value))).quantize(Decimal("0.01"), rounding=ROUND_HALF_UP)
    if rounded == 0:
        return "00.00" if value < 0 else "+00.00"
    sign = "+" if rounded > 0 else "-"
    return f"{sign}{abs(rounded):05.2f}"


def make_object_id(obj_type: str, pos: Vec3) -> str:
    return f"{obj_type}|{fmt_coord(pos[0])}|{fmt_coord(pos[1])}|{fmt_coord(pos[2])}"


def parse_object_id(object_id: str) -> tuple[str, Vec3] | None:
    """(type, position) of a `Type|x|y|z[|suffix]` id; the suffix names the type when present."""
    parts = object_id.split("|")
    if len(parts) not in (4, 5) or not parts[0]:
        return None
    try:
        pos = (float(parts[1]), float(parts[2]), float(parts[3]))
    except ValueError:
        return None
    obj_type = parts[4].rsplit("_", 1)[0] if len(parts) == 5 else parts[0]
    return obj_type, pos


# type -> (width, height, depth, anchor); anchor in {"bottom", "top", "center"}
_SIZES: dict[str, tuple[float, float, float, str]] = {
    "ArmChair": (0.9, 0.9, 0.9, "bottom"), "Bed": (1.6, 0.6, 2.1, "bottom"),
    "Cabinet": (0.6, 0.7, 0.55, "center"), "CoffeeMachine": (0.3, 0.4, 0.3, "center"),
    "CoffeeTable": (1.0, 0.45, 0.6, "bottom"), "CounterTop": (1.6, 0.9, 0.65, "top"),
    "Desk": (1.3, 0.75, 0.65, "bottom"), "DeskLamp": (0.25, 0.5, 0.25, "bottom"),
    "DiningTable": (1.5, 0.75, 0.9, "bottom"), "Drawer": (0.5, 0.15, 0.5, "center"),
    "Dresser": (1.2, 0.8, 0.5, "bottom"), "Faucet": (0.15, 0.2, 0.15, "center"),
    "FloorLamp": (0.4, 1.6, 0.4, "bottom"), "Fridge": (0.8, 1.8, 0.75, "bottom"),
    "GarbageCan": (0.35, 0.4, 0.35, "bottom"), "HandTowelHolder": (0.3, 0.3, 0.1, "center"),
    "Microwave": (0.5, 0.3, 0.4, "center"), "Ottoman": (0.6, 0.45, 0.6, "bottom"),
    "Safe": (0.5, 0.5, 0.5, "bottom"), "Shelf": (0.8, 0.05, 0.35, "center"),
    "SideTable": (0.6, 0.6, 0.5, "bottom"), "SinkBasin": (0.55, 0.2, 0.45, "center"),
    "Sink": (0.6, 0.3, 0.5, "center"), "Sofa": (2.0, 0.85, 0.9, "bottom"),
    "StoveBurner": (0.3, 0.05, 0.3, "center"), "StoveKnob": (0.05, 0.05, 0.05, "center"),
    "TVStand": (1.2, 0.55, 0.45, "bottom"), "Toilet": (0.45, 0.85, 0.7, "bottom"),
    "ToiletPaperHanger": (0.2, 0.15, 0.15, "center"), "TowelHolder": (0.5, 0.3, 0.1, "center"),
    "Cart": (0.6, 0.9, 0.5, "bottom"), "BathtubBasin": (1.4, 0.4, 0.7, "center"),
    "LaundryHamper": (0.5, 0.6, 0.4, "bottom"), "Toaster": (0.3, 0.2, 0.2, "bottom"),
    "Television": (1.0, 0.6, 0.1, "bottom"), "Chair": (0.5, 0.9, 0.5, "bottom"),
    # movable objects (pivot at the bottom)
    "Apple": (0.09, 0.09, 0.09, "bottom"), "Bread": (0.25, 0.12, 0.12, "bottom"),
    "Laptop": (0.35, 0.03, 0.25, "bottom"), "Pillow": (0.5, 0.15, 0.35, "bottom"),
    "BasketBall": (0.25, 0.25, 0.25, "bottom"), "BaseballBat": (0.07, 0.07, 0.9, "bottom"),
    "TennisRacket": (0.3, 0.03, 0.7, "bottom"), "Box": (0.4, 0.3, 0.3, "bottom"),
    "Pan": (0.3, 0.08, 0.3, "bottom"), "Pot": (0.3, 0.15, 0.3, "bottom"), "Plate": (0.25, 0.03, 0.25, "bottom"),
    "Bowl": (0.18, 0.08, 0.18, "bottom"), "Mug": (0.1, 0.1, 0.1, "bottom"), "Cup": (0.08, 0.11, 0.08, "bottom"),
    "Book": (0.2, 0.05, 0.25, "bottom"), "Cloth": (0.3, 0.02, 0.3, "bottom"), "Plunger": (0.15, 0.45, 0.15, "bottom"),
    "Kettle": (0.2, 0.2, 0.2, "bottom"), "Lettuce": (0.18, 0.16, 0.18, "bottom"), "Potato": (0.1, 0.07, 0.1, "bottom"),
    "Tomato": (0.09, 0.08, 0.09, "bottom"), "Knife": (0.03, 0.03, 0.3, "bottom"), "ButterKnife": (0.03, 0.02, 0.2, "bottom"),
    "Statue": (0.15, 0.3, 0.15, "bottom"), "Vase": (0.15, 0.3, 0.15, "bottom"), "WateringCan": (0.3, 0.25, 0.15, "bottom"),
    "Newspaper": (0.3, 0.02, 0.4, "bottom"), "KeyChain": (0.06, 0.02, 0.06, "bottom"), "CreditCard": (0.08, 0.01, 0.05, "bottom"),
    "Egg": (0.05, 0.06, 0.05, "bottom"), "HandTowel": (0.3, 0.4, 0.05, "center"), "Towel": (0.4, 0.6, 0.05, "center"),
    "ToiletPaper": (0.11, 0.11, 0.11, "bottom"), "SoapBar": (0.08, 0.03, 0.05, "bottom"), "RemoteControl": (0.05, 0.02, 0.18, "bottom"),
    "CellPhone": (0.07, 0.01, 0.14, "bottom"), "AlarmClock": (0.15, 0.1, 0.08, "bottom"), "CD": (0.12, 0.01, 0.12, "bottom"),
    "Pencil": (0.01, 0.01, 0.18, "bottom"), "Pen": (0.01, 0.01, 0.15, "bottom"), "Watch": (0.05, 0.02, 0.05, "bottom"),
    "TeddyBear": (0.3, 0.35, 0.25, "bottom"), "TissueBox": (0.2, 0.12, 0.12, "bottom"),
}
_FLOOR_FURNITURE = frozenset({
    "ArmChair", "Bed", "CoffeeTable", "Desk", "DiningTable", "Dresser", "FloorLamp", "Fridge", "GarbageCan",
    "Ottoman", "SideTable", "Sofa", "TVStand", "Toilet", "Cart", "LaundryHamper", "Chair",
})
_DEFAULT = (0.12, 0.12, 0.12, "bottom")
_SLICE = (0.07, 0.07, 0.03, "bottom")


@dataclass(frozen=True, slots=True)
class Box:
    lo: Vec3
    hi: Vec3

    @property
    def center(self) -> Vec3:
        return ((self.lo[0] + self.hi[0]) / 2, (self.lo[1] + self.hi[1]) / 2, (self.lo[2] + self.hi[2]) / 2)

    def contains_xz(self, x: float, z: float, margin: float = 0.0) -> bool:
        return self.lo[0] - margin <= x <= self.hi[0] + margin and self.lo[2] - margin <= z <= self.hi[2] + margin

    @property
    def footprint(self) -> float:
        return (self.hi[0] - self.lo[0]) * (self.hi[2] - self.lo[2])


def size_of(obj_type: str) -> tuple[float, float, float, str]:
    if obj_type.endswith(("Sliced", "Cracked")):
        return _SLICE
    return _SIZES.get(obj_type, _DEFAULT)


def box_for(obj_type: str, pos: Vec3, facing: int | None = None) -> Box:
    """The box of an object at `pos`; `facing` (0/90/180/270) is the yaw the agent looks at it with."""
    width, height, depth, anchor = size_of(obj_type)
    if facing is not None and facing % 180 == 90:  # approached along x: depth runs along x
        sx, sz = depth, width
    else:
        sx, sz = width, depth
    x, y, z = pos
    if anchor == "bottom":
        if obj_type in _FLOOR_FURNITURE and y > 0.3:
            y0, y1 = 0.0, y + 0.05  # floor furniture recorded by its top: stand it on the floor
        else:
            y0, y1 = y, y + height
    elif anchor == "top" and y >= 0.5:
        y0, y1 = max(0.0, y - height), y
    elif anchor == "top":  # a counter recorded by its base (bathroom vanities): stand it on that
        y0, y1 = y, y + height
    else:
        y0, y1 = y - height / 2, y + height / 2
    return Box((x - sx / 2, y0, z - sz / 2), (x + sx / 2, y1, z + sz / 2))
