"""Episode videos on the composition side. The drawing is `robogpt_orchestrator.web.video.write_video`
(the one renderer: the viewer's route, `robogpt episode video` and `eval episodes --videos` all use
it); this module runs it in process on evaluation rows, names their files, and downloads a stored
episode's video from the orchestrator's route.

    EvalVideos(out, "failures").add(row)   -> out/videos/<safe key>__<ablation>.mp4 (failed rows only)
    render_row(row, folder, path)           -> one results.jsonl line as a video, in process
    download(client, target, path)          -> GET /episodes/{id}/video.mp4 (or NAME/INDEX of an evaluation)
"""

from __future__ import annotations

import asyncio
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

VIDEO_CHOICES = ("failures", "all")
UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
EPISODE_ID = re.compile(r"^[A-Za-z0-9_-]{1,128}$")
EVAL_TARGET = re.compile(r"^([A-Za-z0-9._-]{1,128})/(\d{1,8})$")


def safe_name(text: str, limit: int = 160) -> str:
    """`text` as a file name: runs of anything but letters, digits and . _ + - become one '_'."""
    return UNSAFE.sub("_", str(text)).strip("_.")[:limit] or "episode"


def video_name(row: dict[str, Any], fmt: str = "mp4") -> str:
    return f"{safe_name(row.get('key', 'episode'))}__{safe_name(row.get('ablation', 'run'))}.{fmt}"


def succeeded(row: dict[str, Any]) -> bool:
    return bool((row.get("metrics") or {}).get("success"))


def wanted(row: dict[str, Any], which: str) -> bool:
    """Whether `--videos which` asks for a video of this row (one that ran: a not-run row has no steps)."""
    if row.get("not_run") or not isinstance(row.get("steps"), list) or not isinstance(row.get("task"), dict):
        return False
    return which == "all" or not succeeded(row)


def _partial(path: Path) -> Path:
    """Where a file is written before it takes its name (the suffix kept: it picks the container)."""
    return path.with_name(f".{path.stem}.part{path.suffix}")


class LocalRenderer:
    """Renders results.jsonl lines in this process, on an in-process simulator of its own."""

    def __init__(self) -> None:
        self._loop = asyncio.new_event_loop()
        self._simulator = None

    def render(self, row: dict[str, Any], folder: Path, path: Path, *, fmt: str = "mp4", fps: float | None = None):
        from robogpt_orchestrator.web.sources import EvaluationRow
        from robogpt_orchestrator.web.video import DEFAULT_FPS, write_video

        if self._simulator is None:
            from robogpt_simulator.inprocess import InProcessSimulatorClient

            self._simulator = InProcessSimulatorClient()
        source = EvaluationRow(Path(folder), Path(folder).name, 0, row, 0.0)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = _partial(path)
        info = self._loop.run_until_complete(
            write_video(self._simulator, source, partial, fmt=fmt, fps=fps or DEFAULT_FPS))
        partial.replace(path)  # a video that is there is whole (a rerun skips it)
        info.path = path
        return info

    def close(self) -> None:
        self._loop.close()


def render_row(row: dict[str, Any], folder: Path, path: Path, *, fmt: str = "mp4", fps: float | None = None):
    """One results.jsonl line (of the evaluation folder `folder`) as a video at `path`."""
    renderer = LocalRenderer()
    try:
        return renderer.render(row, folder, path, fmt=fmt, fps=fps)
    finally:
        renderer.close()


class EvalVideos:
    """`eval episodes --videos failures|all`: a video per finished row into `out/videos/`."""

    def __init__(self, out: Path, which: str, *, fps: float | None = None,
                 warn: Callable[[str], None] | None = None) -> None:
        if which not in VIDEO_CHOICES:
            raise ValueError(f"--videos is one of {', '.join(VIDEO_CHOICES)}")
        self.out, self.which, self.fps, self.warn = out, which, fps, warn
        self.folder = out / "videos"
        self.written: list[Path] = []
        self.failed: list[str] = []
        self._renderer: LocalRenderer | None = None

    def path(self, row: dict[str, Any]) -> Path:
        return self.folder / video_name(row)

    def add(self, row: dict[str, Any]) -> Path | None:
        """The row's video, written unless it is there already; None when the row wants none or it failed
        (a video that cannot be made is a warning, never a failed evaluation)."""
        if not wanted(row, self.which):
            return None
        path = self.path(row)
        if path.exists():
            return path
        if self._renderer is None:
            self._renderer = LocalRenderer()
        try:
            info = self._renderer.render(row, self.out, path, fps=self.fps)
        except Exception as exc:  # noqa: BLE001 - see above
            self.failed.append(str(row.get("key")))
            if self.warn is not None:
                self.warn(f"no video for {row.get('key')!r} ({row.get('ablation')}): {type(exc).__name__}: {exc}")
            return None
        if info.diverged_at is not None and self.warn is not None:
            self.warn(f"{path.name}: the replay differs from the recording from step {info.diverged_at}")
        self.written.append(path)
        return path

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# ---- from the orchestrator ------------------------------------------------------------------------------
class VideoError(RuntimeError):
    pass


def route(target: str, fmt: str) -> str:
    """The viewer's video route of `target`: an episode id, or NAME/INDEX (line INDEX of evaluation NAME)."""
    m = EVAL_TARGET.match(target)
    if m:
        return f"/evaluations/{m[1]}/episodes/{int(m[2])}/video.{fmt}"
    if EPISODE_ID.match(target):
        return f"/episodes/{target}/video.{fmt}"
    raise VideoError(f"{target!r} is neither an episode id nor NAME/INDEX of an evaluation")


def default_url() -> str:
    """The local stack's orchestrator (`robogpt up`), else http://127.0.0.1:8000."""
    from robogpt_shared.stack_state import StackState, state_dir

    try:
        state = StackState.load(state_dir())
    except (OSError, ValueError, KeyError, TypeError):
        state = None
    return (state.urls().get("orchestrator") if state else None) or "http://127.0.0.1:8000"


def download(client: httpx.Client, target: str, path: Path, *, fmt: str = "mp4", fps: float | None = None
             ) -> tuple[int, int | None]:
    """Fetches the video of `target` into `path`: (bytes, the step the replay diverged at or None).
    Raises VideoError with the orchestrator's error code and message."""
    params = {"fps": fps} if fps is not None else None
    try:
        response = client.get(route(target, fmt), params=params)
    except httpx.HTTPError as exc:
        raise VideoError(f"the orchestrator at {client.base_url} is unreachable: {exc}") from exc
    if response.status_code != 200:
        try:
            err = response.json()["error"]
            why = f"{err['code']}: {err['message']}"
        except (ValueError, KeyError, TypeError):
            why = response.text[:300]
        raise VideoError(f"{response.status_code} {why}")
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = _partial(path)
    partial.write_bytes(response.content)
    partial.replace(path)
    diverged = response.headers.get("X-Replay-Diverged-At")
    return len(response.content), int(diverged) if diverged and diverged.isdigit() else None
