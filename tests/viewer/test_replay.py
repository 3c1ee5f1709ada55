"""Replays: the frame of step k, replayed from the recorded actions, is the frame the agent saw."""

from __future__ import annotations

import asyncio
import base64
from pathlib import Path

import pytest

from robogpt_shared.contracts.viewer import FrameNotReady
from robogpt_orchestrator.tasks import parse_task
from robogpt_orchestrator.web.replay import ReplayCache, action_of


class Recorded:
    def __init__(self, run, key: str = "k", records=None) -> None:
        self.key, self.task, self.seed, self.data_dirs = key, parse_task(run.task), 0, []
        self.recs = list(run.records if records is None else records)

    async def count(self) -> int:
        return len(self.recs)

    async def records(self, start: int, stop: int):
        return self.recs[start:stop]


def _cache(**kw) -> ReplayCache:
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    return ReplayCache(InProcessSimulatorClient(), **kw)


def test_the_live_run_exercises_moves_and_interactions(live_run):
    actions = [r.action for r in live_run.records]
    assert len(actions) >= 12 and {"MoveAhead", "PickupObject", "OpenObject", "PutObject"} <= set(actions)
    assert all(r.success for r in live_run.records)
    assert all(r.pose is not None for r in live_run.records)  # Body records the pose after each step
    assert [r.pose for r in live_run.records] == [o.pose for o in live_run.observations[1:]]
    put = [r for r in live_run.records if r.action == "PutObject"]
    assert all(action_of(r).receptacle_object_id == r.object_id for r in put)


def test_replayed_frames_equal_the_live_frames_forward_back_and_after_eviction(live_run):
    async def go():
        cache = _cache(kept_frames=3)
        source = Recorded(live_run)
        n = len(live_run.records)
        for k in [0, 3, n, 1, n - 2, 2]:  # forward, to the end, back (reset), forward again
            frame, session = await cache.frame(source, k)
            live = live_run.observations[k].frames
            assert frame.rgb == base64.b64decode(live.rgb), f"rgb of step {k}"
            assert frame.segmentation == live.segmentation, f"segmentation of step {k}"
            assert frame.pose == live_run.observations[k].pose
            assert frame.record == (live_run.records[k - 1] if k else None)
            assert session.diverged_at is None
        return cache

    cache = asyncio.run(go())
    assert cache.steps_replayed > len(live_run.records)  # going back re-stepped from the reset


def test_a_kept_frame_is_served_without_stepping_again(live_run):
    async def go():
        cache = _cache()
        source = Recorded(live_run)
        await cache.frame(source, 6)
        before = cache.steps_replayed
        frame, _ = await cache.frame(source, 2)
        assert cache.steps_replayed == before and frame.rgb == base64.b64decode(live_run.observations[2].frames.rgb)

    asyncio.run(go())


def test_known_objects_grow_with_the_steps(live_run):
    async def go():
        cache = _cache()
        source = Recorded(live_run)
        _, session = await cache.frame(source, len(live_run.records))
        early, late = session.known(0), session.known(len(live_run.records))
        assert early and len(late) > len(early)
        assert {o.object_id for o in early} <= {o.object_id for o in late}
        assert all(o.first_seen == 0 for o in early)
        seen0 = {o.object_id for o in live_run.observations[0].visible_objects if o.visible}
        assert {o.object_id for o in early} == seen0

    asyncio.run(go())


def test_a_record_that_does_not_match_the_replay_is_reported(live_run):
    records = [r.model_copy() for r in live_run.records]
    moved = records[4].pose.model_copy(update={"x": records[4].pose.x + 1.0})
    records[4] = records[4].model_copy(update={"pose": moved})

    async def go():
        _, session = await _cache().frame(Recorded(live_run, records=records), 8)
        return session.diverged_at

    assert asyncio.run(go()) == 5


def test_steps_not_taken_yet_are_not_ready(live_run):
    async def go(source, k):
        await _cache().frame(source, k)

    with pytest.raises(FrameNotReady):
        asyncio.run(go(Recorded(live_run), len(live_run.records) + 1))
    with pytest.raises(FrameNotReady):
        asyncio.run(go(Recorded(live_run, records=[]), 0))


def test_images_are_pngs_of_the_frame_size(live_run):
    import cv2
    import numpy as np

    async def go():
        frame, _ = await _cache().frame(Recorded(live_run), 5)
        return frame

    frame = asyncio.run(go())
    for view in ("rgb", "depth", "segmentation"):
        image = cv2.imdecode(np.frombuffer(frame.png(view), np.uint8), cv2.IMREAD_COLOR)
        assert image is not None and image.shape == (300, 300, 3), view
    seg = cv2.imdecode(np.frombuffer(frame.png("segmentation"), np.uint8), cv2.IMREAD_COLOR)
    assert len(np.unique(seg.reshape(-1, 3), axis=0)) > 3  # one colour per instance, not a blank image


def test_evaluation_steps_round_trip(live_run):
    from robogpt_orchestrator.results import pack_step, unpack_step

    for r in live_run.records:
        back = unpack_step(r.index, pack_step(r))
        assert (back.action, back.object_id, back.success, back.plan_step) == (r.action, r.object_id, r.success, r.plan_step)
        assert abs(back.pose.x - r.pose.x) < 1e-3 and back.pose.rotation == pytest.approx(r.pose.rotation, abs=1e-2)


def test_replay_task_writes_uploaded_trajectories_beside_the_results(tmp_path: Path):
    from robogpt_cli.evaluation import Item, replay_task
    from robogpt_shared.contracts.episode import AlfredTask

    shipped = Item("a", AlfredTask(trajectory="valid_seen/x/y"), "i")
    assert replay_task(shipped, tmp_path) == shipped.task.model_dump(mode="json")
    uploaded = Item("b/c", None, "i", traj={"scene": {"floor_plan": "FloorPlan1"}})
    task = replay_task(uploaded, tmp_path)
    assert task["kind"] == "alfred" and task["file"].startswith("tasks/")
    assert (tmp_path / task["file"]).read_text() == '{"scene": {"floor_plan": "FloorPlan1"}}'
