"""An episode as a video: its step records replayed in the simulator, one frame per step.

Each frame is the egocentric RGB view with the simulator's top-down map of the scene beside it (the
agent's triangle where it stands, its path so far drawn over the map), and a caption: the
instruction, the step (k of n), its action and whether it succeeded, and the plan step that action
served. Frame 0 is the task's reset, frame k the view after the k-th recorded action, so a video of
n steps has n + 1 frames. The same `write_video` serves the viewer's download route
(`/episodes/{id}/video.mp4`), `robogpt episode video` and `robogpt eval episodes --videos`.

MP4 is MPEG-4 Part 2 (`mp4v`, what OpenCV's wheels can write: VLC, ffplay, QuickTime and most
players open it; browsers mostly do not, hence the GIF). A GIF is kept in memory until it is
written, so its frames are drawn at half size.

Replays are checked as the viewer checks them (the action's success, the pose within 1e-4):
`VideoInfo.diverged_at` names the first step that differs.
"""

from __future__ import annotations

import asyncio
import base64
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from robogpt_shared.contracts.episode import StepRecord
from robogpt_shared.contracts.simulator import Observation
from robogpt_shared.contracts.viewer import FrameNotReady, ReplayEpisode
from robogpt_shared.kit.errors import Conflict, InvalidInput, ServiceError
from robogpt_orchestrator.web.replay import ReplaySource, action_of, diverges, replay_reset

FORMATS = {"mp4": "video/mp4", "gif": "image/gif"}
DEFAULT_FPS = 4.0
MAX_FPS = 30.0
CAPTION_LINE = 18
CAPTION_PAD = 8
GAP = 4
AGENT_BGR = (30, 30, 220)  # the simulator's agent triangle, (220, 30, 30) RGB: no object is drawn in it
PATH_BGR = (200, 120, 20)
OK_BGR, FAILED_BGR, TEXT_BGR, DIM_BGR = (30, 130, 30), (30, 30, 200), (20, 20, 20), (110, 110, 110)


class EpisodeNotFinished(Conflict):
    """A video is of a finished episode (a running one is still growing)."""

    code = "episode_not_finished"


class VideoSource(ReplaySource, Protocol):
    """A replay source that also says what the viewer shows of its episode (plan, instruction, status)."""

    def episode(self) -> ReplayEpisode: ...


@dataclass
class VideoInfo:
    path: Path
    frames: int
    size: tuple[int, int]  # (width, height)
    diverged_at: int | None


# ---- drawing --------------------------------------------------------------------------------------------
def _decode_png(data: bytes) -> np.ndarray:
    import cv2

    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError("not a PNG image")
    return image


def _ascii(text: str) -> str:
    return text.encode("ascii", "replace").decode("ascii")  # OpenCV's fonts draw ASCII only


def _fit(text: str, width: int, scale: float) -> str:
    import cv2

    text = _ascii(text)
    if cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)[0][0] <= width:
        return text
    while text and cv2.getTextSize(text + "...", cv2.FONT_HERSHEY_SIMPLEX, scale, 1)[0][0] > width:
        text = text[:-1]
    return text + "..."


def _agent_at(topdown: np.ndarray) -> tuple[float, float] | None:
    """Where the simulator drew the agent (the centroid of its triangle), in the map's pixels."""
    ys, xs = np.nonzero(np.all(topdown == AGENT_BGR, axis=-1))
    return (float(xs.mean()), float(ys.mean())) if len(xs) else None


class PoseMap:
    """The map when the simulator draws none (a backend without a top-down view): the recorded poses,
    as the viewer's map draws them, scaled to the episode's extent."""

    def __init__(self, poses: list[tuple[float, float]], size: int) -> None:
        xs, zs = [p[0] for p in poses] or [0.0], [p[1] for p in poses] or [0.0]
        pad = 0.6
        self.x0, self.z1 = min(xs) - pad, max(zs) + pad
        span = max(max(xs) - min(xs) + 2 * pad, max(zs) - min(zs) + 2 * pad, 2.0)
        self.size, self.scale = size, size / span

    def px(self, x: float, z: float) -> tuple[int, int]:
        return int((x - self.x0) * self.scale), int((self.z1 - z) * self.scale)

    def image(self, x: float, z: float, rotation: float) -> np.ndarray:
        import math

        import cv2

        img = np.full((self.size, self.size, 3), 245, np.uint8)
        a = math.radians(rotation)
        tip = (x + 0.3 * math.sin(a), z + 0.3 * math.cos(a))
        left = (x + 0.12 * math.sin(a - 2.3), z + 0.12 * math.cos(a - 2.3))
        right = (x + 0.12 * math.sin(a + 2.3), z + 0.12 * math.cos(a + 2.3))
        cv2.fillPoly(img, [np.array([self.px(*tip), self.px(*left), self.px(*right)], np.int32)], AGENT_BGR)
        return img


class Composer:
    """Lays out one video frame: RGB | map, and the caption under both."""

    def __init__(self, rgb_shape: tuple[int, int], map_shape: tuple[int, int], scale: float = 1.0) -> None:
        h, w = rgb_shape
        self.scale = scale
        self.rgb_h, self.rgb_w = h, w
        mh, mw = map_shape
        fit = min(h / mh, 2 * w / mw)  # the map as tall as the view, at most twice as wide
        self.map_w, self.map_h = max(1, round(mw * fit)), max(1, round(mh * fit))
        self.fit = fit
        width = w + GAP + self.map_w
        height = h + 3 * CAPTION_LINE + 2 * CAPTION_PAD
        self.width, self.height = width + width % 2, height + height % 2  # even sides: what codecs expect
        w, h = round(self.width * scale), round(self.height * scale)
        self.size = (w + w % 2, h + h % 2)  # (width, height) of the frames written, scaled, sides even

    def frame(self, rgb: np.ndarray, topdown: np.ndarray, path: list[tuple[float, float]],
              lines: list[tuple[str, tuple[int, int, int]]]) -> np.ndarray:
        import cv2

        canvas = np.full((self.height, self.width, 3), 255, np.uint8)
        if rgb.shape[:2] != (self.rgb_h, self.rgb_w):
            rgb = cv2.resize(rgb, (self.rgb_w, self.rgb_h), interpolation=cv2.INTER_AREA)
        canvas[:self.rgb_h, :self.rgb_w] = rgb
        view = topdown.copy()
        agent = np.all(view == AGENT_BGR, axis=-1)
        if len(path) > 1:
            points = np.array([[round(x), round(y)] for x, y in path], np.int32)
            cv2.polylines(view, [points], False, PATH_BGR, max(1, round(3 / self.fit)), cv2.LINE_AA)
            view[agent] = AGENT_BGR  # the agent stays on top of its path
        view = cv2.resize(view, (self.map_w, self.map_h), interpolation=cv2.INTER_AREA)
        x0 = self.rgb_w + GAP
        canvas[:self.map_h, x0:x0 + self.map_w] = view
        cv2.rectangle(canvas, (x0, 0), (x0 + self.map_w - 1, self.map_h - 1), (200, 200, 200), 1)
        y = self.rgb_h + CAPTION_PAD + CAPTION_LINE - 5
        for text, colour in lines:
            cv2.putText(canvas, _fit(text, self.width - 12, 0.45), (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1,
                        cv2.LINE_AA)
            y += CAPTION_LINE
        if self.scale != 1.0:
            canvas = cv2.resize(canvas, self.size, interpolation=cv2.INTER_AREA)
        return canvas


def caption(episode: ReplayEpisode, k: int, n: int, record: StepRecord | None
            ) -> list[tuple[str, tuple[int, int, int]]]:
    """The caption of frame k: the instruction; the step, its action and result; the plan step it served."""
    plan = episode.plan
    if record is None:
        step, colour = f"Step 0/{n}: the start (the task's reset)", TEXT_BGR
    else:
        what = f"{record.action} {record.object_id}" if record.object_id else record.action
        result = "ok" if record.success else "FAILED" + (f": {record.error_message}" if record.error_message else "")
        step, colour = f"Step {k}/{n}: {what} - {result}", OK_BGR if record.success else FAILED_BGR
    if k == n and not episode.live:
        why = f": {episode.failure.code}" if episode.failure is not None and episode.failure.code else ""
        step += f"   [episode {episode.status.value}{why}]"
    i = record.plan_step if record is not None else None
    if i is not None and 0 <= i < len(plan):
        subgoal = f"Plan step {i + 1}/{len(plan)}: {plan[i]}"
    elif record is None:
        subgoal = f"Plan: {len(plan)} steps" + (f", first: {plan[0]}" if plan else "")
    else:
        subgoal = "Plan step: - (an action outside the plan)"
    return [(episode.instruction or "(no instruction)", DIM_BGR), (step, colour), (subgoal, TEXT_BGR)]


# ---- writing --------------------------------------------------------------------------------------------
class _Mp4:
    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        import cv2

        self.writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
        if not self.writer.isOpened():
            raise ServiceError("OpenCV cannot write MP4 (mp4v) here")

    def add(self, image: np.ndarray) -> None:
        self.writer.write(image)

    def close(self) -> None:
        self.writer.release()


class _Gif:
    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        self.path, self.duration, self.frames = path, max(10, round(1000 / fps)), []

    def add(self, image: np.ndarray) -> None:
        self.frames.append(image)

    def close(self) -> None:
        import cv2

        if not hasattr(cv2, "imencodeanimation"):
            raise ServiceError("this OpenCV cannot write GIFs (animations need OpenCV 4.11 or later)")
        animation = cv2.Animation()
        animation.frames = self.frames
        animation.durations = [self.duration] * len(self.frames)
        animation.loop_count = 0  # loop for ever
        ok, buf = cv2.imencodeanimation(".gif", animation)
        if not ok:
            raise ServiceError("GIF encoding failed")
        self.path.write_bytes(buf.tobytes())
        self.frames = []


async def write_video(simulator, source: VideoSource, out: Path, *, fmt: str = "mp4",
                      fps: float = DEFAULT_FPS) -> VideoInfo:
    """Replays `source` on `simulator` (a SimulatorPort: reset, step, topdown, close_episode) and writes
    its video to `out`: frame 0 the reset, then one frame per recorded step."""
    if fmt not in FORMATS:
        raise InvalidInput(f"no video format {fmt!r}", detail={"formats": list(FORMATS)})
    if not 0 < fps <= MAX_FPS:
        raise InvalidInput(f"fps is more than 0 and at most {MAX_FPS:g}")
    episode = source.episode()
    n = await source.count()
    records = await source.records(0, n)
    reset = await simulator.reset(replay_reset(source))
    sim_episode = reset.episode_id
    poses = [(reset.observation.pose.x, reset.observation.pose.z)]
    poses += [(r.pose.x, r.pose.z) for r in records if r.pose is not None]
    writer = composer = pose_map = None
    size = (0, 0)
    path: list[tuple[float, float]] = []
    diverged_at = None

    async def topdown(observation: Observation) -> np.ndarray:
        nonlocal pose_map
        if pose_map is None:
            try:
                return _decode_png(await simulator.topdown(sim_episode))
            except (ServiceError, NotImplementedError, ValueError):
                pose_map = PoseMap(poses, observation.frames.height if observation.frames else 300)
        p = observation.pose
        return pose_map.image(p.x, p.z, p.rotation)

    async def add(k: int, observation: Observation, record: StepRecord | None) -> None:
        nonlocal writer, composer, size
        frames = observation.frames
        if frames is None:
            raise FrameNotReady("the simulator returned no frames for this step", detail={"step": k})
        rgb = _decode_png(base64.b64decode(frames.rgb))
        top = await topdown(observation)
        if pose_map is not None:
            where = pose_map.px(observation.pose.x, observation.pose.z)
            at = (float(where[0]), float(where[1]))
        else:
            at = _agent_at(top)
        if at is not None:
            path.append(at)
        if composer is None:
            composer = Composer(rgb.shape[:2], top.shape[:2], scale=0.5 if fmt == "gif" else 1.0)
            size = composer.size
            writer = (_Gif if fmt == "gif" else _Mp4)(out, fps, size)
        lines, drawn = caption(episode, k, n, record), list(path)
        await asyncio.to_thread(lambda: writer.add(composer.frame(rgb, top, drawn, lines)))

    try:
        await add(0, reset.observation, None)
        for k, record in enumerate(records, 1):
            result = await simulator.step(sim_episode, action_of(record))
            if diverges(result, record) and diverged_at is None:
                diverged_at = k
            await add(k, result.observation, record)
        await asyncio.to_thread(writer.close)
    except BaseException:
        if isinstance(writer, _Mp4):
            writer.close()  # release the codec; the caller drops the partial file
        raise
    finally:
        try:
            await simulator.close_episode(sim_episode)
        except ServiceError:
            pass
    return VideoInfo(out, n + 1, size, diverged_at)


async def render_video(simulator, source: VideoSource, *, fmt: str = "mp4", fps: float = DEFAULT_FPS
                       ) -> tuple[bytes, VideoInfo]:
    """`write_video` into a temporary file, returned as bytes (what the viewer's route answers)."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="robogpt-video-") as tmp:
        info = await write_video(simulator, source, Path(tmp) / f"episode.{fmt}", fmt=fmt, fps=fps)
        return info.path.read_bytes(), info
