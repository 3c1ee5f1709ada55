"""The viewer's routes: pages (HTML), their JSON, replayed frames (PNG) and the static files.

    GET /                                         recent episodes and the form that starts one
    GET /episodes/{id}/view                       the episode page (live while it runs, a replay after)
    GET /episodes/{id}/replay                     ReplayResponse: state and step records
    GET /episodes/{id}/frames/{k}                 FrameInfo of step k (replays up to it)
    GET /episodes/{id}/frames/{k}/{view}.png      rgb | depth | segmentation of step k
    GET /evaluations, /evaluations/{name}         JSON; /evaluations/{name}/view the comparison page
    GET /evaluations/{name}/table.png             the folder's chart
    GET /episodes/{id}/video.{mp4,gif}            the finished episode as a video (web/video.py), ?fps=N
    GET /evaluations/{name}/episodes/{i}/...      view, replay, frames, video: as for an episode
    GET /static/{file}                            viewer.css, viewer.js, index.js, evaluation.js
"""

from __future__ import annotations

import asyncio
import re
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, Path as PathParam, Query
from fastapi.responses import HTMLResponse, Response

from robogpt_shared import alfred
from robogpt_shared.contracts.episode import REFERENCE_PLANNER, EpisodeNotFound, EpisodeOptions
from robogpt_shared.contracts.viewer import (
    EvaluationListResponse,
    EvaluationNotFound,
    EvaluationResponse,
    FrameInfo,
    ReplayResponse,
)
from robogpt_shared.kit.errors import NotFound
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.web import pages
from robogpt_orchestrator.web.replay import VIEWS, ReplayCache
from robogpt_orchestrator.web.sources import NAME, EpisodeSource, Evaluations
from robogpt_orchestrator.web.video import DEFAULT_FPS, FORMATS, MAX_FPS, EpisodeNotFinished, render_video

EPISODE_ID = re.compile(r"^[A-Za-z0-9_-]{1,128}$")
EpisodeId = Annotated[str, PathParam(min_length=1, max_length=128, pattern=r"^[A-Za-z0-9_-]+$")]
EvalName = Annotated[str, PathParam(min_length=1, max_length=128, pattern=NAME.pattern)]
Step = Annotated[int, PathParam(ge=0, le=1000)]
Index = Annotated[int, PathParam(ge=0, le=10_000_000)]
View = Annotated[str, PathParam(pattern=r"^(rgb|depth|segmentation)$")]
VideoFormat = Annotated[str, PathParam(pattern=r"^(mp4|gif)$")]
Fps = Annotated[float, Query(gt=0, le=MAX_FPS, description="frames (steps) per second")]
VIDEO_RESPONSES = {200: {"content": {media: {} for media in FORMATS.values()}}}
STATIC = {"viewer.css": "text/css", "viewer.js": "text/javascript", "index.js": "text/javascript",
          "evaluation.js": "text/javascript"}
NO_STORE = {"Cache-Control": "no-store"}
FRAME_CACHE = {"Cache-Control": "no-cache"}  # a restarted attempt re-records step k


class UnknownStatic(NotFound):
    code = "unknown_static_file"


@cache
def _static(name: str) -> bytes:
    return resources.files("robogpt_orchestrator.web").joinpath("static", name).read_bytes()


def shipped_tasks(data_dirs: list[Path], limit: int = 200) -> list[dict[str, str]]:
    """The task picker: the shipped valid_seen, unseen_dev and unseen_test trajectories, then traj_data.json
    files in the data folders."""
    tasks = [{"group": f"ALFRED {split} (shipped)", "value": f"trajectory:{tid}",
              "label": tid.split("/", 1)[1], "instruction": alfred.annotation(row, 0) or "",
              "steps": "\n".join(alfred.step_instructions(row) or [])}
             for split in ("valid_seen", "unseen_dev", "unseen_test")
             for tid, row in sorted(alfred.load_split(split).items())]
    files = []
    for root in data_dirs:
        root = Path(root)
        if root.is_dir():
            for path in sorted(root.rglob("traj_data.json")):
                files.append({"group": f"files in {root}", "value": f"file:{path}",
                              "label": str(path.relative_to(root)), "instruction": ""})
                if len(files) >= limit:
                    break
    return tasks + files


def build_web_router(service: EpisodeService, store: EpisodeStore, replay: ReplayCache, *,
                     data_dirs: list[Path], eval_dirs: list[Path]) -> APIRouter:
    router = APIRouter(tags=["viewer"])
    evaluations = Evaluations(eval_dirs)
    task_cache: dict[str, list[dict[str, str]]] = {}

    def html(text: str, status: int = 200) -> HTMLResponse:
        return HTMLResponse(text, status_code=status, headers=NO_STORE)

    async def episode_source(episode_id: str) -> EpisodeSource:
        return EpisodeSource(store, await store.get(episode_id), data_dirs)

    async def frame_info(source, k: int, base: str) -> FrameInfo:
        frame, session = await replay.frame(source, k)
        return FrameInfo(step=k, steps_available=await source.count(), pose=frame.pose, held_object=frame.held_object,
                         action=frame.record, visible=frame.visible, known=session.known(k),
                         diverged_at=session.diverged_at,
                         images={v: f"{base}/{k}/{v}.png" for v in VIEWS})

    async def frame_png(source, k: int, view: str) -> Response:
        frame, _ = await replay.frame(source, k)
        return Response(frame.png(view), media_type="image/png", headers=FRAME_CACHE)

    # ---- pages ----------------------------------------------------------------------------------
    @router.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def index() -> HTMLResponse:
        if "tasks" not in task_cache:
            task_cache["tasks"] = shipped_tasks(data_dirs)
        listed = await service.list(None, 50)
        known = await service.planner_backends() if service.planner_backends is not None else None
        backends = (*(known or (EpisodeOptions().planner_backend,)), REFERENCE_PLANNER)
        return html(pages.index_page(listed.episodes, task_cache["tasks"], evaluations.list(), backends))

    @router.get("/episodes/{episode_id}/view", response_class=HTMLResponse, include_in_schema=False)
    async def episode_view(episode_id: str) -> HTMLResponse:
        if not EPISODE_ID.match(episode_id):
            return html(pages.not_found_page("That is not an episode id.", "Ids are letters, digits, - and _."), 404)
        try:
            state = await store.get(episode_id)
        except EpisodeNotFound:
            return html(pages.not_found_page(f"There is no episode {episode_id}.",
                                             "It may have expired, or the link is mistyped."), 404)
        return html(pages.episode_page(state.instruction, f"/episodes/{episode_id}/replay",
                                       f"/episodes/{episode_id}/events", ("/", "Episodes")))

    @router.get("/evaluations/{name}/view", response_class=HTMLResponse, include_in_schema=False)
    async def evaluation_view(name: str) -> HTMLResponse:
        try:
            detail = evaluations.detail(name, f"/evaluations/{name}/table.png")
        except EvaluationNotFound:
            return html(pages.not_found_page(f"There is no evaluation {name[:128]}.",
                                             "Evaluations are the results folders under ORCHESTRATOR_EVAL_DIRS."), 404)
        return html(pages.evaluation_page(detail))

    @router.get("/evaluations/{name}/episodes/{index}/view", response_class=HTMLResponse, include_in_schema=False)
    async def evaluation_episode_view(name: str, index: str) -> HTMLResponse:
        try:
            row = evaluations.row(name, int(index)) if index.isdigit() else None
        except EvaluationNotFound:
            row = None
        if row is None or not row.replayable:
            return html(pages.not_found_page(f"Evaluation {name[:128]} has no replayable episode {index[:20]}.",
                                             "Results written before replays were recorded cannot be replayed."), 404)
        title = row.row.get("instruction") or row.row.get("key") or f"episode {index}"
        return html(pages.episode_page(str(title), f"/evaluations/{name}/episodes/{index}/replay", None,
                                       (f"/evaluations/{name}/view", f"Evaluation {name}")))

    @router.get("/static/{name}", include_in_schema=False)
    async def static(name: str) -> Response:
        if name not in STATIC:
            raise UnknownStatic(f"no static file {name[:64]!r}")
        return Response(_static(name), media_type=STATIC[name], headers={"Cache-Control": "no-cache"})

    # ---- episode JSON and frames ----------------------------------------------------------------
    @router.get("/episodes/{episode_id}/replay", response_model=ReplayResponse)
    async def episode_replay(episode_id: EpisodeId) -> ReplayResponse:
        source = await episode_source(episode_id)
        return ReplayResponse(episode=source.episode(), steps=await store.steps(episode_id),
                              frames=f"/episodes/{episode_id}/frames")

    @router.get("/episodes/{episode_id}/frames/{k}", response_model=FrameInfo)
    async def episode_frame(episode_id: EpisodeId, k: Step) -> FrameInfo:
        return await frame_info(await episode_source(episode_id), k, f"/episodes/{episode_id}/frames")

    @router.get("/episodes/{episode_id}/frames/{k}/{view}.png", response_class=Response,
                responses={200: {"content": {"image/png": {}}}})
    async def episode_frame_png(episode_id: EpisodeId, k: Step, view: View) -> Response:
        return await frame_png(await episode_source(episode_id), k, view)

    # ---- evaluations ----------------------------------------------------------------------------
    @router.get("/evaluations", response_model=EvaluationListResponse)
    async def list_evaluations() -> EvaluationListResponse:
        return EvaluationListResponse(evaluations=evaluations.list())

    @router.get("/evaluations/{name}", response_model=EvaluationResponse)
    async def get_evaluation(name: EvalName) -> EvaluationResponse:
        return evaluations.detail(name, f"/evaluations/{name}/table.png")

    @router.get("/evaluations/{name}/table.png", response_class=Response, responses={200: {"content": {"image/png": {}}}})
    async def evaluation_chart(name: EvalName) -> Response:
        path = evaluations.folder(name) / "table.png"
        if not path.is_file():
            raise EvaluationNotFound(f"evaluation {name!r} has no table.png")
        return Response(path.read_bytes(), media_type="image/png", headers=NO_STORE)

    def _row(name: str, index: int):
        row = evaluations.row(name, index)
        if not row.replayable:
            raise EvaluationNotFound(f"episode {index} of {name!r} carries no replay data (an older results line)")
        return row

    @router.get("/evaluations/{name}/episodes/{index}/replay", response_model=ReplayResponse)
    async def evaluation_replay(name: EvalName, index: Index) -> ReplayResponse:
        row = _row(name, index)
        return ReplayResponse(episode=row.episode(), steps=await row.records(0, await row.count()),
                              frames=f"/evaluations/{name}/episodes/{index}/frames")

    @router.get("/evaluations/{name}/episodes/{index}/frames/{k}", response_model=FrameInfo)
    async def evaluation_frame(name: EvalName, index: Index, k: Step) -> FrameInfo:
        return await frame_info(_row(name, index), k, f"/evaluations/{name}/episodes/{index}/frames")

    @router.get("/evaluations/{name}/episodes/{index}/frames/{k}/{view}.png", response_class=Response,
                responses={200: {"content": {"image/png": {}}}})
    async def evaluation_frame_png(name: EvalName, index: Index, k: Step, view: View) -> Response:
        return await frame_png(_row(name, index), k, view)

    # ---- videos (one at a time: each is a replay of its own on the simulator) -------------------
    video_lock = asyncio.Lock()

    async def video(source, fmt: str, fps: float, name: str) -> Response:
        async with video_lock:
            data, info = await render_video(await replay.simulator(), source, fmt=fmt, fps=fps)
        headers = {**NO_STORE, "Content-Disposition": f'attachment; filename="{name}.{fmt}"'}
        if info.diverged_at is not None:
            headers["X-Replay-Diverged-At"] = str(info.diverged_at)
        return Response(data, media_type=FORMATS[fmt], headers=headers)

    @router.get("/episodes/{episode_id}/video.{fmt}", response_class=Response, responses=VIDEO_RESPONSES)
    async def episode_video(episode_id: EpisodeId, fmt: VideoFormat, fps: Fps = DEFAULT_FPS) -> Response:
        source = await episode_source(episode_id)
        if not source.state.status.finished:
            status = source.state.status.value
            raise EpisodeNotFinished(f"episode {episode_id} is {status}: its video is made once it ends",
                                     detail={"status": status})
        return await video(source, fmt, fps, f"episode-{episode_id}")

    @router.get("/evaluations/{name}/episodes/{index}/video.{fmt}", response_class=Response,
                responses=VIDEO_RESPONSES)
    async def evaluation_video(name: EvalName, index: Index, fmt: VideoFormat,
                               fps: Fps = DEFAULT_FPS) -> Response:
        return await video(_row(name, index), fmt, fps, f"{name}-{index}")

    return router
