"""Wire models of the perception service (RoboSkill's eyes) and its error codes.

Frames follow `robogpt_shared.geometry`: RGB and segmentation as base64 PNG, depth as base64
float32 little-endian metres, poses in AI2-THOR's world frame. The semantic map is a
(2 + C) x M x M binary grid: channel 0 `obstacle`, channel 1 `explored`, then one channel per
object type chosen when the map is created.
"""

from __future__ import annotations

from typing import Literal

from pydantic import ConfigDict, Field

from robogpt_shared.contracts.base import Contract
from robogpt_shared.geometry import FRAME_SIZE, Pose
from robogpt_shared.kit.errors import Conflict, InvalidInput, NotFound, Unavailable

MAP_CHANNEL_OBSTACLE = "obstacle"
MAP_CHANNEL_EXPLORED = "explored"
GRID_ENCODING = "zlib-packbits-base64"


class UnknownEpisode(NotFound):
    """No map exists for this episode (create it with POST /episodes/{id}/map)."""

    code = "unknown_episode"


class InvalidEpisodeId(InvalidInput):
    code = "invalid_episode_id"


class MapExists(Conflict):
    """A map with a different configuration already exists for this episode."""

    code = "map_exists"


class MapConflict(Conflict):
    """Concurrent updates kept winning the race; the frame was not applied, retry it."""

    code = "map_conflict"


class InvalidImage(InvalidInput):
    """A payload that is not the declared image (bad base64, not a PNG, wrong channels)."""

    code = "invalid_image"


class FrameShapeMismatch(InvalidInput):
    code = "frame_shape_mismatch"


class InvalidDepth(InvalidInput):
    """Depth with NaN, infinite or negative values (0 means "no reading" and is allowed)."""

    code = "invalid_depth"


class MissingGroundTruth(InvalidInput):
    """The `gt` backend needs the frame's depth and segmentation."""

    code = "missing_ground_truth"


class UnknownInstance(InvalidInput):
    """The segmentation holds an instance id that the `instances` list does not name."""

    code = "unknown_instance"


class DuplicateInstance(InvalidInput):
    code = "duplicate_instance"


class PoseOffMap(InvalidInput):
    code = "pose_off_map"


class UnknownObjectType(InvalidInput):
    code = "unknown_object_type"


class ModelNotLoaded(Unavailable):
    """The `learned` backend is still loading its networks (readiness is false meanwhile)."""

    code = "model_not_loaded"


class CreateMapRequest(Contract):
    """Configure an episode's map. Channels: every large object type (of `scene` when given) plus
    the small types in `targets` and `candidates` and their relatives (every kind of bottle for
    Glassbottle, the sliced form of a sliceable type)."""

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"targets": ["Apple"], "candidates": ["Tomato", "Potato"], "scene": "FloorPlan1"}]})

    targets: list[str] = Field(default_factory=list, max_length=64, description="goal object types")
    candidates: list[str] = Field(default_factory=list, max_length=64, description="Re-Plan candidate types")
    scene: str | None = Field(None, max_length=32, description='ALFRED floor plan, e.g. "FloorPlan12" or "12"')
    confirm_pixels: int | None = Field(None, ge=1, le=FRAME_SIZE * FRAME_SIZE, description="threshold p")
    origin: tuple[float, float] | None = Field(None, description="world (x, z) of the map centre; default: first pose")


class MapInfo(Contract):
    episode_id: str
    version: int
    channels: list[str]
    resolution: float = Field(description="metres per cell")
    size: int = Field(description="M: cells per side")
    origin: tuple[float, float] | None = Field(description="world (x, z) of the map centre; null before the first frame")
    confirm_pixels: int
    frames: int
    backend: str


class CreateMapResponse(MapInfo):
    created: bool


class FrameInstance(Contract):
    """One entry of the id -> object list that travels beside the segmentation PNG."""

    id: int = Field(ge=1, le=65535, description="value in the segmentation PNG (0 = nothing)")
    object_type: str = Field(min_length=1, max_length=64)
    object_id: str | None = Field(None, max_length=128)


class FrameRequest(Contract):
    # an 8 x 8 frame of a dining table and an apple, with its ground truth
    # (robogpt_perception.synthetic.frame_payload)
    model_config = ConfigDict(json_schema_extra={"examples": [{
        "rgb": "iVBORw0KGgoAAAANSUhEUgAAAAgAAAAICAIAAABLbSncAAAASElEQVQIHW3BoQ3AMAwEwP9lssevE1Be"
               "UGRg7i2MMps3qBTJzHesFCasFCasFCas1Ps9uNwCjXsdNLdA414HzS3QWClMWClMfk5kE+GqR7hzAAAA"
               "AElFTkSuQmCC",
        "depth": "XrrJQV66yUFeuslBXrrJQV66yUFeuslBXrrJQV66yUE/fAZBP3wGQT98BkE/fAZBP3wGQT98BkE/fAZB"
                 "P3wGQeVhoUDlYaFA5WGhQOVhoUDlYaFA5WGhQOVhoUDlYaFA2YtmQHMlAEBzJQBAcyUAQNmLZkDZi2ZA"
                 "2YtmQNmLZkBB69c/QevXP0Hr1z9B69c/VFAzQFRQM0BUUDNAVFAzQJB77D+Qe+w/kHvsP5B77D8WthJA"
                 "FrYSQBa2EkAWthJA1kf4P9ZH+D/WR/g/1kf4P9ZH+D/WR/g/1kf4P9ZH+D8xLdc/MS3XPzEt1z8xLdc/"
                 "MS3XPzEt1z8xLdc/MS3XPw==",
        "segmentation": "iVBORw0KGgoAAAANSUhEUgAAAAgAAAAIEAAAAACx9D0UAAAAKklEQVQIHVXBwQ3AIAwAMV/Zf2WECq/Y"
                        "yZAMyZB8ftuV5dmuLM92JUMyHLNsAxHbKXHOAAAAAElFTkSuQmCC",
        "instances": [{"id": 1, "object_type": "Floor"},
                      {"id": 3, "object_type": "DiningTable", "object_id": "DiningTable|3"},
                      {"id": 4, "object_type": "Apple", "object_id": "Apple|4"}],
        "pose": {"x": 0.0, "z": 0.0, "rotation": 0.0, "horizon": 30.0, "camera_height": 1.576},
        "step": 0, "width": 8, "height": 8}]})

    rgb: str = Field(description="base64 PNG, RGB")
    depth: str | None = Field(None, description="base64 float32 little-endian, metres, planar depth")
    segmentation: str | None = Field(None, description="base64 16-bit PNG of instance ids")
    instances: list[FrameInstance] = Field(default_factory=list, max_length=4096)
    pose: Pose
    step: int = Field(ge=0)
    width: int = Field(FRAME_SIZE, ge=8, le=1024)
    height: int = Field(FRAME_SIZE, ge=8, le=1024)


class ObservedObject(Contract):
    object_type: str
    object_id: str | None = None
    pixels: int = Field(description="pixels of this instance in the frame")
    centroid: tuple[float, float, float] | None = Field(description="world (x, y, z) mean of its depth points")
    cell: tuple[int, int] | None = Field(description="(row, col) of the centroid in the map; null if off it")
    mapped: bool = Field(description="whether its type has a map channel")


class FrameResponse(Contract):
    episode_id: str
    step: int
    version: int
    inventory: list[str] = Field(description="V_t: object types detected so far and still on the map")
    confirmed: list[str] = Field(description="V-bar_t: inventory types seen with at least p pixels in a frame")
    objects: list[ObservedObject]
    cleared: list[str] = Field(description="types whose stale map positions this frame removed")


class MapObject(Contract):
    """A connected blob of one object channel."""

    object_type: str
    cells: int
    centroid: tuple[float, float] = Field(description="world (x, z)")
    cell: tuple[int, int] = Field(description="(row, col) of the blob's cell nearest its centroid")
    confirmed: bool


class MapResponse(MapInfo):
    step: int | None
    agent: Pose | None
    path: list[tuple[float, float]] = Field(description="world (x, z) of every frame's pose")
    inventory: list[str]
    confirmed: list[str]
    objects: list[MapObject]
    grid_encoding: Literal["zlib-packbits-base64"] = GRID_ENCODING
    grid: str = Field(
        description="base64 of zlib(np.packbits(grid)), grid uint8 (channels, size, size); "
        "row = z axis, col = x axis; cell (r, c) spans x in origin_x + (c - size/2) * res + [0, res)"
    )


class DeleteMapResponse(Contract):
    episode_id: str
    deleted: bool
