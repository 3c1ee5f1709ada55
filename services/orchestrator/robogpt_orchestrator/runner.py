"""`AgentRunner`: the worker's EpisodeRunner that runs the RoboGPT loop on the downstream services.

Plan (the planner, with a fallback to its default backend when the one asked for is not ready; the
planner backend `reference` takes an ALFRED task's reference plan instead: the agent alone),
reset the simulator, run the loop (robogpt_orchestrator.agent.episode), score with ALFRED's metrics.
Progress goes to the episode store through the fenced RunContext: the plan, the current subgoal,
steps and failed actions, every low-level step, every re-plan. An episode whose goal holds at the
end is `succeeded`; otherwise it is `failed` with the reason (`goal_not_met`, `target_not_found`,
`truncated`) and its metrics; a downstream error fails it with the error's code.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path

from robogpt_shared.contracts.episode import (
    EpisodeFailure,
    EpisodeMetrics,
    EpisodeOptions,
    EpisodeState,
    EpisodeStatus,
    REFERENCE_PLANNER,
)
from robogpt_shared.contracts.orchestrator import PlanRejected
from robogpt_shared.contracts.planner import PlanRequest
from robogpt_shared.kit.errors import ServiceError, Unavailable
from robogpt_shared.plan.metrics import plans_equal

from robogpt_orchestrator.agent.downstream import Downstream
from robogpt_orchestrator.agent.episode import LoopOptions, Outcome, Progress, run_episode
from robogpt_orchestrator.tasks import ResolvedTask, resolve_task


@dataclass
class EpisodeResult:
    status: EpisodeStatus
    metrics: EpisodeMetrics | None
    failure: EpisodeFailure | None
    plan: list
    outcome: Outcome | None = None


REFERENCE = REFERENCE_PLANNER


async def make_plan(downstream: Downstream, instruction: str, backend: str, steps: list[str] | None = None,
                    reference: list | None = None) -> list:
    if backend == REFERENCE:
        if not reference:
            raise PlanRejected("this task has no reference plan (only ALFRED tasks do)", detail={"backend": backend})
        return list(reference)
    try:
        response = await downstream.planner.plan(PlanRequest(instruction=instruction, steps=steps, backend=backend))
    except Unavailable:  # its default / fallback
        response = await downstream.planner.plan(PlanRequest(instruction=instruction, steps=steps))
    if not response.plan:
        raise PlanRejected("the planner produced no plan for this instruction", detail={"instruction": instruction[:300]})
    return list(response.plan)


async def run_task(downstream: Downstream, state: EpisodeState, data_dirs: list[Path],
                   progress: Progress | None = None,
                   on_plan: Callable[[list], Awaitable[None]] | None = None) -> EpisodeResult:
    """A stored episode: its task resolved against `data_dirs`, then run."""
    task = resolve_task(state.task, data_dirs, state.options)
    return await run_resolved(downstream, task, state.instruction, state.step_instructions, state.options,
                              map_id=f"ep-{state.episode_id}-{state.attempt}", progress=progress, on_plan=on_plan)


async def run_resolved(downstream: Downstream, task: ResolvedTask, instruction: str, step_instructions: list[str],
                       options: EpisodeOptions, *, map_id: str, progress: Progress | None = None,
                       on_plan: Callable[[list], Awaitable[None]] | None = None) -> EpisodeResult:
    """Plan, reset, run the loop, score: one episode of a resolved task (the evaluation calls this
    directly with the tasks it read itself)."""
    plan = await make_plan(downstream, instruction, options.planner_backend, step_instructions or None,
                           task.reference)
    if on_plan is not None:
        await on_plan(plan)
    reset = await downstream.simulator.reset(task.reset)
    try:
        outcome = await run_episode(downstream, reset, plan, LoopOptions(replan=options.replan), progress,
                                    simulator_sightings=options.perception_backend == "gt", map_id=map_id)
    finally:
        try:
            await downstream.simulator.close_episode(reset.episode_id)
        except ServiceError:
            pass
    g = outcome.goal
    metrics = EpisodeMetrics(
        success=g.success, goal_conditions_met=g.satisfied_conditions, goal_conditions_total=g.total_conditions,
        steps=outcome.steps, expert_steps=reset.expert_path_length,
        hlp_correct=None if task.reference is None else plans_equal(plan, task.reference),
    )
    if g.success:
        return EpisodeResult(EpisodeStatus.SUCCEEDED, metrics, None, outcome.plan, outcome)
    reason = "goal_not_met" if outcome.end_reason == "plan_done" else outcome.end_reason
    message = {"goal_not_met": "the plan ran to its end but the goal does not hold",
               "target_not_found": "a Navigate target was not found after searching (and Re-Plan found no substitute)",
               "truncated": f"ALFRED's limits ended the episode ({outcome.steps} steps, {outcome.failures} failed actions)",
               }[reason]
    return EpisodeResult(EpisodeStatus.FAILED, metrics, EpisodeFailure(code=reason, message=message), outcome.plan, outcome)


@dataclass
class AgentRunner:
    """EpisodeRunner for the Worker: one Downstream bundle shared by the episodes it runs."""

    downstream_for: Callable[[str], Awaitable[Downstream]]
    data_dirs: list[Path] = field(default_factory=list)

    async def run(self, state: EpisodeState, ctx) -> EpisodeState:
        downstream = await self.downstream_for(state.options.perception_backend)

        async def on_plan(plan: list) -> None:
            def put(s: EpisodeState) -> EpisodeState:
                s.plan = list(plan)
                return s
            await ctx.update(put)
            await ctx.event("plan", {"plan": [p.text for p in plan]})

        async def on_plan_step(i: int, plan: list, body) -> None:
            def put(s: EpisodeState) -> EpisodeState:
                s.plan, s.step_index = list(plan), i
                s.steps_taken, s.failed_actions = body.steps, body.failures
                return s
            await ctx.update(put)
            await ctx.event("subgoal", {"index": i, "step": plan[i].text, "steps": body.steps})

        async def on_replan(record, plan: list) -> None:
            def put(s: EpisodeState) -> EpisodeState:
                s.replans = [*s.replans, record]
                s.plan = list(plan)
                return s
            await ctx.update(put)
            await ctx.event("replan", record.model_dump(mode="json"))

        result = await run_task(downstream, state, self.data_dirs,
                                Progress(on_step=ctx.record_step, on_plan_step=on_plan_step, on_replan=on_replan),
                                on_plan=on_plan)
        latest = await ctx.update(lambda s: s)
        update = {"status": result.status, "metrics": result.metrics, "failure": result.failure,
                  "plan": result.plan}
        if result.outcome is not None:
            update |= {"steps_taken": result.outcome.steps, "failed_actions": result.outcome.failures}
        return latest.model_copy(update=update)
