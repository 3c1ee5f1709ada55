"""The agent end to end in process: a real ALFRED valid_seen episode through the Worker, bad tasks,
the data-folder check, and a downstream service that is down."""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
import redis.asyncio as aioredis

pytest.importorskip("robogpt_simulator", reason="needs the built-in simulator")
pytest.importorskip("robogpt_planner", reason="needs the planner")

from robogpt_cli.inprocess import InProcessFactory
from robogpt_orchestrator.agent.downstream import http_downstream
from robogpt_orchestrator.queue import ensure_group
from robogpt_orchestrator.runner import AgentRunner
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.tasks import check_path, resolve_task
from robogpt_orchestrator.worker import Worker, WorkerConfig
from robogpt_shared.contracts.episode import EpisodeStatus
from robogpt_shared.contracts.orchestrator import (
    AlfredTask,
    CreateEpisodeRequest,
    EpisodeOptions,
    TaskPathRefused,
    UnknownTask,
)
from robogpt_shared.store import EpisodeStore

TRAJ = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_011015_541062"


@pytest.fixture(scope="module")
def factory(redis_url):
    return InProcessFactory(redis_url, key_prefix=f"t{uuid.uuid4().hex[:6]}:")


@pytest.fixture
async def env(redis_url):
    prefix = f"a{uuid.uuid4().hex[:8]}"
    redis = aioredis.Redis.from_url(redis_url)
    store = EpisodeStore(redis, prefix=prefix)
    await ensure_group(redis, prefix)
    yield store, EpisodeService(store, redis, idempotency_ttl_s=60)
    await redis.aclose()


def _traj_id() -> str:
    from robogpt_shared.alfred import load_split

    return next(t for t in sorted(load_split("valid_seen")) if t.startswith(TRAJ.rsplit("/", 1)[0]))


async def test_a_real_valid_seen_episode_succeeds_through_the_worker(env, factory):
    store, service = env
    request = CreateEpisodeRequest(instruction="Put the soap bottle in the cabinet under the sink.",
                                   task=AlfredTask(trajectory=_traj_id()),
                                   options=EpisodeOptions(planner_backend="template"))
    state, _ = await service.create(request, None)
    worker = Worker(store, AgentRunner(factory.bundle), WorkerConfig(consumer="t", block_ms=50))
    assert await worker.run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.SUCCEEDED, final.failure
    assert [s.text for s in final.plan][:2] == ["Navigate SoapBottle", "Pickup SoapBottle"]
    m = final.metrics
    assert m.success and m.goal_conditions_met == m.goal_conditions_total and m.hlp_correct is True
    assert 0 < m.steps <= 200 and m.expert_steps and final.steps_taken == m.steps
    steps = await store.steps(state.episode_id)
    assert len(steps) == m.steps and any(s.action == "PutObject" and s.success for s in steps)


async def test_an_unknown_trajectory_is_refused_before_it_is_queued(env):
    store, service = env
    with pytest.raises(UnknownTask):
        await service.create(CreateEpisodeRequest(instruction="do it", task=AlfredTask(trajectory="valid_seen/nope/none")),
                             None)
    assert await store.list(before=None, limit=10) == []


def test_task_files_outside_the_data_folders_are_refused_unread(tmp_path):
    inside = tmp_path / "data"
    inside.mkdir()
    outside = tmp_path / "secret.json"
    outside.write_text("{}")
    with pytest.raises(TaskPathRefused):
        check_path(str(outside), [inside])
    with pytest.raises(TaskPathRefused):
        check_path(str(inside / ".." / "secret.json"), [inside])
    (inside / "link.json").symlink_to(outside)
    with pytest.raises(TaskPathRefused):
        resolve_task(AlfredTask(file=str(inside / "link.json")), [inside])
    with pytest.raises(UnknownTask):
        resolve_task(AlfredTask(file=str(inside / "missing.json")), [inside])
    assert check_path(str(inside / "x.json"), [inside]) == (inside / "x.json").resolve()


async def test_a_downstream_service_down_fails_the_episode_with_its_reason(env):
    store, service = env
    dead = "http://127.0.0.1:9"  # nothing listens on the discard port
    downstream = http_downstream(simulator_url=dead, perception_url=dead, planner_url=dead, replan_url=dead,
                                 timeout=1.0, retries=0)

    async def downstream_for(_: str):
        return downstream

    state, _ = await service.create(CreateEpisodeRequest(instruction="put a mug away",
                                                         task=AlfredTask(trajectory=_traj_id())), None)
    await Worker(store, AgentRunner(downstream_for, data_dirs=[Path("/nonexistent")]),
                 WorkerConfig(consumer="t", block_ms=50)).run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.FAILED
    assert final.failure.code in {"upstream_unreachable", "unavailable", "upstream_error", "timeout"}, final.failure
    await downstream.aclose()


async def test_an_instruction_the_planner_rejects_fails_the_episode_with_the_planners_code(env, factory):
    store, service = env
    state, _ = await service.create(CreateEpisodeRequest(instruction="hello", task=AlfredTask(trajectory=_traj_id()),
                                                         options=EpisodeOptions(planner_backend="template")), None)
    await Worker(store, AgentRunner(factory.bundle), WorkerConfig(consumer="t", block_ms=50)).run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.FAILED and final.failure.code == "unplannable_instruction"
    assert final.metrics is None and final.plan == []


async def test_step_instructions_reach_the_planner():
    from robogpt_orchestrator.runner import make_plan
    from robogpt_shared.contracts.plan import PlanStep
    from robogpt_shared.contracts.planner import PlanResponse

    seen = []

    class Planner:
        async def plan(self, request):
            seen.append(request)
            return PlanResponse(subgoals=[], plan=[PlanStep(action="Navigate", object="Mug")], backend="robo",
                                model="m", latency_ms=1.0)

    class Bundle:
        planner = Planner()

    await make_plan(Bundle(), "Put a mug in the sink.", "robo", ["Walk to the mug.", "Pick it up."])
    assert seen[0].steps == ["Walk to the mug.", "Pick it up."] and seen[0].backend == "robo"


async def test_an_unseen_floor_plan_lamp_episode_succeeds_with_the_reference_plan(env, redis_url):
    """A held-out floor plan (no catalog entry): the lamp exists because the task's own file names it,
    and planner_backend 'reference' runs the agent on the task's reference plan. (Its own factory: the
    module's holds a Redis client of the first test's event loop.)"""
    from robogpt_shared.alfred import load_split
    from robogpt_simulator.scene import catalog

    store, service = env
    tid, row = next((k, r) for k, r in sorted(load_split("unseen_test").items())
                    if r["task_type"] == "look_at_obj_in_light")
    assert row["scene"]["floor_plan"] not in catalog()["floor_plans"]
    state, _ = await service.create(CreateEpisodeRequest(instruction="look at it in the light", task=AlfredTask(trajectory=tid),
                                                         options=EpisodeOptions(planner_backend="reference")), None)
    factory = InProcessFactory(redis_url, key_prefix=f"t{uuid.uuid4().hex[:6]}:")
    await Worker(store, AgentRunner(factory.bundle), WorkerConfig(consumer="t", block_ms=50)).run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.SUCCEEDED, final.failure
    assert final.metrics.hlp_correct is True and any(s.action == "ToggleOn" for s in final.plan)


async def test_a_reference_plan_for_a_task_without_one_is_refused():
    from robogpt_orchestrator.runner import make_plan
    from robogpt_shared.contracts.orchestrator import PlanRejected

    with pytest.raises(PlanRejected):
        await make_plan(None, "gather three apples", "reference", None, None)
