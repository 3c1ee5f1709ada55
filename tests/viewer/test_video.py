"""Episode videos: the replay of a short episode as MP4 and GIF (one frame for the reset, one per step), the
viewer's download routes and link, and the CLI's download of them."""

from __future__ import annotations

import asyncio
import base64
import uuid
from pathlib import Path

import cv2
import numpy as np
import pytest
import redis.asyncio as aioredis
from fastapi.testclient import TestClient

from robogpt_shared.contracts.episode import EpisodeState, EpisodeStatus
from robogpt_shared.contracts.viewer import ReplayEpisode
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.main import create_app
from robogpt_orchestrator.settings import OrchestratorSettings
from robogpt_orchestrator.tasks import parse_task
from robogpt_orchestrator.web.video import caption, write_video
from tests.viewer.conftest import TASK, write_evaluation

PLAN = ["Navigate SoapBottle", "Pickup SoapBottle", "Navigate Cabinet", "Put Cabinet"]


class Recorded:
    """The live run as a video source (what EpisodeSource and EvaluationRow are to the route)."""

    def __init__(self, run, records=None) -> None:
        self.key, self.task, self.seed, self.data_dirs = "k", parse_task(run.task), 0, []
        self.recs = list(run.records if records is None else records)

    async def count(self) -> int:
        return len(self.recs)

    async def records(self, start: int, stop: int):
        return self.recs[start:stop]

    def episode(self) -> ReplayEpisode:
        return ReplayEpisode(source="evaluation", episode_id="k", status=EpisodeStatus.SUCCEEDED,
                             instruction="Put the soap bottle in the cabinet.", task=TASK, options={}, plan=PLAN,
                             step_index=3, steps_taken=len(self.recs), failed_actions=0, replans=[], metrics=None,
                             failure=None, live=False)


def mp4_frames(path: Path) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    return frames


def gif_frames(path: Path) -> list[np.ndarray]:
    ok, animation = cv2.imreadanimation(str(path))
    assert ok, path
    return list(animation.frames)


def _render(live_run, out: Path, **kw):
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    return asyncio.run(write_video(InProcessSimulatorClient(), Recorded(live_run), out, **kw))


def test_an_mp4_has_the_reset_and_one_frame_per_step_and_shows_the_view(live_run, tmp_path):
    n = len(live_run.records)
    info = _render(live_run, tmp_path / "ep.mp4")
    frames = mp4_frames(tmp_path / "ep.mp4")
    assert info.frames == len(frames) == n + 1 and info.diverged_at is None
    assert frames[0].shape == (info.size[1], info.size[0], 3)
    for k in (0, n):  # the left panel is the RGB frame the agent saw (mp4v is lossy: close, not equal)
        rgb = cv2.imdecode(np.frombuffer(base64.b64decode(live_run.observations[k].frames.rgb), np.uint8),
                           cv2.IMREAD_COLOR)
        h, w = rgb.shape[:2]
        assert np.abs(frames[k][:h, :w].astype(int) - rgb.astype(int)).mean() < 12, k
    assert np.abs(frames[0].astype(int) - frames[n].astype(int)).mean() > 1  # the frames change


def test_a_gif_has_as_many_frames_at_half_size(live_run, tmp_path):
    n = len(live_run.records)
    info = _render(live_run, tmp_path / "ep.gif", fmt="gif", fps=2)
    assert (tmp_path / "ep.gif").read_bytes()[:6] == b"GIF89a"
    frames = gif_frames(tmp_path / "ep.gif")
    mp4 = _render(live_run, tmp_path / "ep.mp4")
    assert info.frames == len(frames) == n + 1
    assert abs(frames[0].shape[1] - mp4.size[0] / 2) <= 2 and abs(frames[0].shape[0] - mp4.size[1] / 2) <= 2


def test_a_replay_that_differs_from_its_records_is_reported(live_run, tmp_path):
    records = [r.model_copy() for r in live_run.records]
    records[4] = records[4].model_copy(update={"pose": records[4].pose.model_copy(update={"x": records[4].pose.x + 1})})
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    info = asyncio.run(write_video(InProcessSimulatorClient(), Recorded(live_run, records), tmp_path / "d.mp4"))
    assert info.diverged_at == 5 and info.frames == len(records) + 1


def test_the_caption_names_the_step_its_action_and_the_plan_step(live_run):
    episode = Recorded(live_run).episode()
    n = len(live_run.records)
    first = [text for text, _ in caption(episode, 0, n, None)]
    assert first[0] == "Put the soap bottle in the cabinet." and first[1].startswith(f"Step 0/{n}")
    record = live_run.records[4].model_copy(update={"plan_step": 1, "success": False, "error_message": "too far"})
    texts = [text for text, _ in caption(episode, 5, n, record)]
    assert texts[1].startswith(f"Step 5/{n}: {record.action}") and "FAILED: too far" in texts[1]
    assert texts[2] == "Plan step 2/4: Pickup SoapBottle"
    last = [text for text, _ in caption(episode, n, n, live_run.records[-1])]
    assert last[1].endswith("[episode succeeded]")


# ---- the viewer's routes ----------------------------------------------------------------------------------
@pytest.fixture
def prefix() -> str:
    return f"vv{uuid.uuid4().hex[:8]}"


@pytest.fixture
def client(redis_url, prefix, tmp_path, live_run):
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    root = tmp_path / "evals"
    write_evaluation(root / "run1", live_run)
    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False, eval_dirs=[root])
    with TestClient(create_app(settings, replay_simulator=InProcessSimulatorClient())) as c:
        yield c


def _store(redis_url: str, prefix: str, records, status: EpisodeStatus) -> str:
    async def go() -> str:
        redis = aioredis.Redis.from_url(redis_url)
        store = EpisodeStore(redis, prefix=prefix)
        state = EpisodeState(episode_id=uuid.uuid4().hex, instruction="Put the soap bottle in the cabinet.",
                             task=TASK, options={"seed": 0}, status=status)
        await store.create(state)
        for r in records:
            await store.append_step(state.episode_id, r)
        await redis.aclose()
        return state.episode_id

    return asyncio.run(go())


def test_the_video_route_answers_a_finished_episodes_mp4(client, redis_url, prefix, live_run, tmp_path):
    eid = _store(redis_url, prefix, live_run.records, EpisodeStatus.SUCCEEDED)
    r = client.get(f"/episodes/{eid}/video.mp4")
    assert r.status_code == 200 and r.headers["content-type"] == "video/mp4"
    assert r.headers["content-disposition"] == f'attachment; filename="episode-{eid}.mp4"'
    (tmp_path / "got.mp4").write_bytes(r.content)
    assert len(mp4_frames(tmp_path / "got.mp4")) == len(live_run.records) + 1
    gif = client.get(f"/episodes/{eid}/video.gif", params={"fps": 8})
    assert gif.status_code == 200 and gif.headers["content-type"] == "image/gif" and gif.content[:6] == b"GIF89a"


def test_the_video_route_refuses_unknown_running_and_malformed(client, redis_url, prefix, live_run):
    r = client.get("/episodes/0123456789abcdef/video.mp4")
    assert r.status_code == 404 and r.json()["error"]["code"] == "episode_not_found"
    assert set(r.json()["error"]) >= {"code", "message", "detail", "request_id"}
    running = _store(redis_url, prefix, live_run.records[:3], EpisodeStatus.RUNNING)
    r = client.get(f"/episodes/{running}/video.mp4")
    assert (r.status_code, r.json()["error"]["code"]) == (409, "episode_not_finished")
    for url in (f"/episodes/{running}/video.avi", f"/episodes/{running}/video.mp4?fps=0",
                f"/episodes/{running}/video.mp4?fps=100"):
        assert client.get(url).status_code == 422, url


def test_evaluation_rows_have_videos_too(client, live_run, tmp_path):
    r = client.get("/evaluations/run1/episodes/1/video.gif")  # the failed row: its first 6 steps
    assert r.status_code == 200 and r.headers["content-type"] == "image/gif"
    (tmp_path / "row.gif").write_bytes(r.content)
    assert len(gif_frames(tmp_path / "row.gif")) == 7
    for url, code in (("/evaluations/nope/episodes/0/video.mp4", "evaluation_not_found"),
                      ("/evaluations/run1/episodes/2/video.mp4", "evaluation_not_found"),  # a line without steps
                      ("/evaluations/run1/episodes/9/video.mp4", "evaluation_not_found")):
        r = client.get(url)
        assert (r.status_code, r.json()["error"]["code"]) == (404, code), url


def test_the_episode_page_offers_the_download_once_finished(client, redis_url, prefix, live_run):
    eid = _store(redis_url, prefix, live_run.records, EpisodeStatus.SUCCEEDED)
    html = client.get(f"/episodes/{eid}/view").text
    assert f'href="/episodes/{eid}/video.mp4" download' in html and f'href="/episodes/{eid}/video.gif"' in html
    assert '<p id="downloads" hidden>' in html and "Download video" in html  # viewer.js shows it when not live
    html = client.get("/evaluations/run1/episodes/0/view").text
    assert 'href="/evaluations/run1/episodes/0/video.mp4"' in html
    js = client.get("/static/viewer.js").text
    assert "ui.downloads.hidden = st.episode.live" in js


def test_the_cli_downloads_what_the_route_renders(client, redis_url, prefix, live_run, tmp_path):
    from robogpt_cli.video import VideoError, download

    eid = _store(redis_url, prefix, live_run.records, EpisodeStatus.FAILED)
    size, diverged = download(client, eid, tmp_path / "a.mp4")
    assert size == (tmp_path / "a.mp4").stat().st_size and diverged is None
    assert len(mp4_frames(tmp_path / "a.mp4")) == len(live_run.records) + 1
    download(client, "run1/1", tmp_path / "b.gif", fmt="gif", fps=2)
    assert len(gif_frames(tmp_path / "b.gif")) == 7
    with pytest.raises(VideoError, match="404 episode_not_found"):
        download(client, "0123456789abcdef", tmp_path / "c.mp4")
    with pytest.raises(VideoError, match="neither an episode id"):
        download(client, "../etc", tmp_path / "c.mp4")
    assert not (tmp_path / "c.mp4").exists()
