"""One episode of the RoboGPT loop, from a reset simulator episode and a plan to ALFRED's metrics.

For each plan step: Navigate (skills.find), or the interaction on the visible target. A Navigate
whose target is not found after the search calls Re-Plan with the confirmed inventory V-bar_t and
the rest of the plan, and continues with the rewritten plan (at most `max_replans` times); with
Re-Plan off, or when it abstains, the episode ends there. ALFRED's limits (1000 steps, 10 failed
actions, or the reset's own) end it too: the simulator owns them and says `truncated`. The goal is judged by the simulator after the last action.
"""

from __future__ import annotations

import uuid
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

from robogpt_shared.contracts.episode import ReplanRecord, StepRecord
from robogpt_shared.contracts.perception import CreateMapRequest
from robogpt_shared.contracts.plan import Action as PlanAction
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.replan import Candidate, ReplanRequest
from robogpt_shared.contracts.simulator import GoalStatus, ResetResponse

from robogpt_orchestrator.agent.body import Body, Truncated
from robogpt_orchestrator.agent.downstream import Downstream
from robogpt_orchestrator.agent.skills import SearchBudget, Skills


@dataclass
class LoopOptions:
    replan: bool = True
    max_replans: int = 3
    spin_at_start: bool = True
    search: SearchBudget = field(default_factory=SearchBudget)


@dataclass
class Outcome:
    goal: GoalStatus
    steps: int
    failures: int
    plan: list[PlanStep]
    replans: list[ReplanRecord]
    end_reason: str  # plan_done | target_not_found | truncated


@dataclass
class Progress:
    """Callbacks the worker wires to the episode store; all optional."""

    on_step: Callable[[StepRecord], Awaitable[None]] | None = None
    on_plan_step: Callable[[int, list[PlanStep], Body], Awaitable[None]] | None = None
    on_replan: Callable[[ReplanRecord, list[PlanStep]], Awaitable[None]] | None = None


async def run_episode(downstream: Downstream, reset: ResetResponse, plan: list[PlanStep], options: LoopOptions,
                      progress: Progress | None = None, *, map_id: str | None = None,
                      simulator_sightings: bool = True) -> Outcome:
    progress = progress or Progress()
    map_id = map_id or f"agent-{uuid.uuid4().hex}"
    targets = sorted({s.object for s in plan} | {t for t in (reset.goal.object_type, reset.goal.parent_type,
                                                          reset.goal.toggle_type, reset.goal.mrecep_type) if t})
    await downstream.perception.create_map(map_id, CreateMapRequest(targets=targets[:64], scene=reset.scene))
    body = Body(downstream.simulator, downstream.perception, reset.episode_id, map_id, reset.observation,
                on_step=progress.on_step, simulator_sightings=simulator_sightings)
    skills = Skills(body, budget=options.search)
    replans: list[ReplanRecord] = []
    plan = list(plan)
    reason = "plan_done"
    try:
        await body.perceive()
        try:
            if options.spin_at_start:
                for _ in range(4):
                    await body.act("RotateRight")
            i = 0
            while i < len(plan):
                step = plan[i]
                body.plan_step = i
                if progress.on_plan_step is not None:
                    await progress.on_plan_step(i, plan, body)
                if step.action is PlanAction.NAVIGATE:
                    if not await skills.find(step.object):
                        new_plan = await _replan(downstream, body, plan, i, options, replans)
                        if new_plan is None:
                            reason = "target_not_found"
                            break
                        plan = new_plan
                        if progress.on_replan is not None:
                            await progress.on_replan(replans[-1], plan)
                        continue
                else:
                    await skills.interact(step)
                i += 1
        except Truncated:
            reason = "truncated"
    finally:
        try:
            await downstream.perception.delete_map(map_id)
        except Exception:  # noqa: BLE001 - the map expires on its own; the outcome matters more
            pass
    goal = body.goal or (await downstream.simulator.goal(reset.episode_id)).status  # no action taken: as it stands
    return Outcome(goal, body.steps, body.failures, plan, replans, reason)


async def _replan(downstream: Downstream, body: Body, plan: list[PlanStep], i: int, options: LoopOptions,
                  replans: list[ReplanRecord]) -> list[PlanStep] | None:
    if not options.replan or len(replans) >= options.max_replans:
        return None
    target = plan[i].object
    candidates = [Candidate(object_type=t) for t in body.confirmed if t != target][:64]
    if not candidates:
        return None
    response = await downstream.replan.replan(ReplanRequest(target=target, candidates=candidates, plan=plan[i:]))
    replans.append(ReplanRecord(step_index=i, target=target, replacement=response.replacement,
                                similarity=float(response.similarity)))
    if response.replacement is None or not response.plan:
        return None
    return plan[:i] + list(response.plan)
