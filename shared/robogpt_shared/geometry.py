"""Camera, pose and image conventions shared by every service (renderer, perception, adapters).

World frame (AI2-THOR / Unity): x right, y up, z forward, left-handed, metres. The floor is y = 0.

Agent pose (`Pose`): `x`, `z` (metres, the agent's position on the floor), `rotation` (yaw in
degrees; 0 faces +z, 90 faces +x, i.e. clockwise seen from above; ALFRED uses multiples of 90),
`horizon` (camera pitch in degrees, positive = looking down; ALFRED uses -30..60 in steps of 15)
and `camera_height` (metres above the floor, default `CAMERA_HEIGHT`).

`CAMERA_HEIGHT = 1.576`: AI2-THOR's default agent stands with its centre at y ~ 0.901 and its
camera 0.675 m above that, so the eye is ~1.576 m above the floor. ALFRED does not record it; we fix
it here and every renderer and map uses it.

Camera (`Camera`): an ideal pinhole, 300 x 300 pixels by default as in ALFRED, horizontal field of
view `HFOV_DEG = 60` degrees. ALFRED does not record the FOV; 60 degrees is what FILM and HLSM use
for ALFRED frames (AI2-THOR's `fieldOfView` is vertical; for square frames they coincide).
fx = fy = (width / 2) / tan(hfov / 2) (259.81 for the default), cx = width / 2, cy = height / 2.
Pixel (row i, column j) covers [j, j+1) x [i, i+1) in image coordinates (u right, v down); its
centre (j + 0.5, i + 0.5) is the point sampled by `pixel_rays` and returned by `project`.

Camera coordinates (OpenCV style): X right, Y down, Z along the optical axis. Depth is planar
(z-buffer) depth: the distance along the optical axis, in metres, as AI2-THOR's depth frame.
Pixels with depth <= 0 or not finite mean "no reading" and unproject to NaN.

API (kept small and stable):
    Pose, Camera, DEFAULT_CAMERA, CAMERA_HEIGHT, HFOV_DEG, FRAME_SIZE
    camera_position(pose) -> (3,)            eye position in world coordinates
    camera_rotation(pose) -> (3, 3)          world-from-camera rotation; columns = camera X, Y, Z
    pixel_rays(pose, camera) -> (origin (3,), dirs (H, W, 3))
                                             world rays through pixel centres, scaled so that
                                             origin + depth * dir is the point at planar depth
    unproject(depth, pose, camera) -> (H, W, 3) world points (NaN where no reading; float32 in,
                                             float32 out)
    project(points, pose, camera) -> (uv (..., 2), depth (...))
                                             image coordinates and planar depth; points behind
                                             the camera get depth <= 0 (caller filters)
Image codecs (base64 text for JSON):
    encode_rgb(HxWx3 uint8) / decode_rgb(text, shape=None)         PNG, RGB channel order
    encode_segmentation(HxW int) / decode_segmentation(text, shape=None)
                                             16-bit grayscale PNG of instance ids (0..65535); the
                                             id -> object list travels beside it in the contract
    encode_depth(HxW float) / decode_depth(text, shape)            float32 little-endian, metres
Decoders raise `FrameDecodeError` (a ValueError) for anything that is not the declared image, and
its subclass `FrameShapeError` when the image is well formed but not of the declared size.
"""

from __future__ import annotations

import base64
import binascii
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from robogpt_shared.contracts.base import Finite

CAMERA_HEIGHT = 1.576
HFOV_DEG = 60.0
FRAME_SIZE = 300


class Pose(BaseModel):
    """The agent's pose on the floor plus its camera pitch (see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    x: Finite
    z: Finite
    rotation: Finite = Field(0.0, description="yaw, degrees, 0 = +z, clockwise from above")
    horizon: float = Field(0.0, ge=-90.0, le=90.0, description="pitch, degrees, positive = looking down")
    camera_height: float = Field(CAMERA_HEIGHT, gt=0.0, le=10.0, description="eye height above the floor, m")


@dataclass(frozen=True)
class Camera:
    width: int = FRAME_SIZE
    height: int = FRAME_SIZE
    hfov_deg: float = HFOV_DEG

    @property
    def fx(self) -> float:
        return (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)

    @property
    def fy(self) -> float:
        return self.fx

    @property
    def cx(self) -> float:
        return self.width / 2.0

    @property
    def cy(self) -> float:
        return self.height / 2.0

    def intrinsics(self) -> np.ndarray:
        """The 3 x 3 matrix K with [u, v, 1]^T ~ K @ [X, Y, Z]^T in camera coordinates."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


DEFAULT_CAMERA = Camera()


def camera_position(pose: Pose) -> np.ndarray:
    return np.array([pose.x, pose.camera_height, pose.z], dtype=np.float64)


def camera_rotation(pose: Pose) -> np.ndarray:
    """World-from-camera rotation: its columns are the camera's X (right), Y (down), Z (forward)."""
    yaw = math.radians(pose.rotation)
    pitch = math.radians(pose.horizon)
    forward = np.array([math.sin(yaw) * math.cos(pitch), -math.sin(pitch), math.cos(yaw) * math.cos(pitch)])
    right = np.array([math.cos(yaw), 0.0, -math.sin(yaw)])
    up = np.array([math.sin(yaw) * math.sin(pitch), math.cos(pitch), math.cos(yaw) * math.sin(pitch)])
    return np.stack([right, -up, forward], axis=1)


@cache
def _camera_rays(camera: Camera) -> np.ndarray:
    cols = (np.arange(camera.width) + 0.5 - camera.cx) / camera.fx
    rows = (np.arange(camera.height) + 0.5 - camera.cy) / camera.fy
    xc, yc = np.meshgrid(cols, rows)
    rays = np.stack([xc, yc, np.ones_like(xc)], axis=-1)
    rays.setflags(write=False)
    return rays


def pixel_rays(pose: Pose, camera: Camera = DEFAULT_CAMERA) -> tuple[np.ndarray, np.ndarray]:
    """World ray origin and per-pixel directions with unit planar depth (dir . forward == 1)."""
    return camera_position(pose), _camera_rays(camera) @ camera_rotation(pose).T


def unproject(depth: np.ndarray, pose: Pose, camera: Camera = DEFAULT_CAMERA) -> np.ndarray:
    """World points (H, W, 3) of a planar depth image; NaN where depth <= 0 or not finite.

    float32 depth gives float32 points (fast path for maps); anything else gives float64.
    """
    depth = np.asarray(depth)
    if depth.shape != (camera.height, camera.width):
        raise ValueError(f"depth shape {depth.shape} != camera {(camera.height, camera.width)}")
    dtype = np.float32 if depth.dtype == np.float32 else np.float64
    depth = depth.astype(dtype, copy=False)
    origin, dirs = pixel_rays(pose, camera)
    with np.errstate(invalid="ignore"):
        d = np.where(np.isfinite(depth) & (depth > 0), depth, dtype(np.nan))
    return origin.astype(dtype) + dirs.astype(dtype, copy=False) * d[..., None]


def project(points: np.ndarray, pose: Pose, camera: Camera = DEFAULT_CAMERA) -> tuple[np.ndarray, np.ndarray]:
    """Image coordinates (u, v) and planar depth of world points of shape (..., 3).

    A point at the centre of pixel (i, j) projects to (j + 0.5, i + 0.5). Points with depth <= 0
    are behind the camera; their uv is meaningless and the caller must drop them.
    """
    pts = np.asarray(points, dtype=np.float64)
    cam = (pts - camera_position(pose)) @ camera_rotation(pose)
    z = cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.fx * cam[..., 0] / z + camera.cx
        v = camera.fy * cam[..., 1] / z + camera.cy
    return np.stack([u, v], axis=-1), z


class FrameDecodeError(ValueError):
    """A payload that is not the declared image (bad base64, not a PNG, wrong shape or dtype)."""


class FrameShapeError(FrameDecodeError):
    """A well-formed image whose size is not the declared one."""


class _Recent:
    """The last few frames this process encoded, by their text: decoding one of them is a copy.

    Within one process (the in-process agent: simulator, agent and perception in one loop) a frame is
    encoded once and decoded once or twice; its text is then the key of the array it came from, and
    the decode skips base64 and PNG. A text from anywhere else is decoded as usual. What a hit
    returns equals what decoding the text returns (tests/perception/test_geometry.py). Off (size 0)
    unless a process wires the services together in it: the in-process bundle
    (robogpt_cli.inprocess.InProcessFactory) turns it on; a service behind HTTP
    never decodes its own frames, so there it would only cost copies."""

    def __init__(self, size: int = 0) -> None:
        self.size = size
        self._items: dict[tuple[str, str], np.ndarray] = {}
        self._lock = threading.Lock()

    def keep(self, kind: str, text: str, array: Callable[[], np.ndarray]) -> str:
        """`text`, remembered with `array()` (called only while the memory is on)."""
        if self.size <= 0:
            return text
        with self._lock:
            self._items[(kind, text)] = array()
            while len(self._items) > self.size:
                del self._items[next(iter(self._items))]
        return text

    def get(self, kind: str, text: str) -> np.ndarray | None:
        if self.size <= 0:
            return None
        with self._lock:
            found = self._items.get((kind, text))
        return None if found is None else found.copy()

    def clear(self) -> None:
        with self._lock:
            self._items.clear()


RECENT = _Recent()


def _b64decode(text: str) -> bytes:
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as exc:
        raise FrameDecodeError(f"not valid base64: {exc}") from exc


def _png_encode(image: np.ndarray) -> str:
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("PNG encoding failed")
    return base64.b64encode(buf.tobytes()).decode("ascii")


def _png_decode(text: str, flags: int) -> np.ndarray:
    import cv2

    raw = _b64decode(text)
    if not raw.startswith(b"\x89PNG\r\n\x1a\n"):
        raise FrameDecodeError("payload is not a PNG image")
    image = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), flags)
    if image is None:
        raise FrameDecodeError("PNG image could not be decoded")
    return image


def _check_shape(actual: tuple[int, ...], expected: tuple[int, int] | None) -> None:
    if expected is not None and actual[:2] != tuple(expected):
        raise FrameShapeError(f"image is {actual[0]}x{actual[1]}, declared {expected[0]}x{expected[1]}")


def encode_rgb(rgb: np.ndarray) -> str:
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError("RGB must be an H x W x 3 uint8 array")
    return RECENT.keep("rgb", _png_encode(np.ascontiguousarray(rgb[..., ::-1])), rgb.copy)


def decode_rgb(text: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    import cv2

    if (image := RECENT.get("rgb", text)) is not None:
        _check_shape(image.shape, shape)
        return image
    image = _png_decode(text, cv2.IMREAD_UNCHANGED)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
        raise FrameDecodeError("RGB PNG must be 8-bit with 3 (or 4) channels")
    _check_shape(image.shape, shape)
    return np.ascontiguousarray(image[..., 2::-1])


def encode_segmentation(ids: np.ndarray) -> str:
    ids = np.asarray(ids)
    if ids.ndim != 2 or not np.issubdtype(ids.dtype, np.integer) or ids.min(initial=0) < 0 or ids.max(initial=0) > 65535:
        raise ValueError("segmentation must be an H x W integer array of ids in 0..65535")
    return RECENT.keep("segmentation", _png_encode(ids.astype(np.uint16)), lambda: ids.astype(np.int32))


def decode_segmentation(text: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    import cv2

    if (image := RECENT.get("segmentation", text)) is not None:
        _check_shape(image.shape, shape)
        return image
    image = _png_decode(text, cv2.IMREAD_UNCHANGED)
    if image.ndim != 2 or image.dtype not in (np.uint8, np.uint16):
        raise FrameDecodeError("segmentation PNG must be single-channel 8- or 16-bit")
    _check_shape(image.shape, shape)
    return image.astype(np.int32)


def encode_depth(depth: np.ndarray) -> str:
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise ValueError("depth must be an H x W array")
    little = depth.astype("<f4")
    return RECENT.keep("depth", base64.b64encode(little.tobytes()).decode("ascii"), lambda: little.astype(np.float32))


def decode_depth(text: str, shape: tuple[int, int]) -> np.ndarray:
    height, width = shape
    if (depth := RECENT.get("depth", text)) is not None:
        if depth.size != height * width:
            raise FrameShapeError(f"depth payload is {depth.size * 4} bytes, declared {height}x{width} float32 "
                                  f"needs {height * width * 4}")
        return depth.reshape(height, width)
    raw = _b64decode(text)
    if len(raw) != height * width * 4:
        raise FrameShapeError(f"depth payload is {len(raw)} bytes, declared {height}x{width} float32 needs {height * width * 4}")
    return np.frombuffer(raw, dtype="<f4").reshape(height, width).astype(np.float32)
