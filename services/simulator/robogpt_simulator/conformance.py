"""The conformance check every backend passes (Gymnasium's env_checker, for our Simulator seam).

`run_conformance(make_sim, options)` builds fresh simulators with `make_sim()` and checks the
lifecycle and the error contract; it returns one `Check` per rule. `assert_conforms` raises with
the failed ones. Rules: step before reset raises EpisodeNotStarted; reset gives a typed Observation
(frames of the declared size, depth finite and positive, segmentation ids that name objects); the
same seed gives the same observation; rotations compose; a failed physical action is data, not an
exception; a malformed action raises InvalidAction and an unknown id UnknownObject, both leaving the
state unchanged; 10 failures truncate and a step after the end raises EpisodeOver; a reset's smaller
`max_failures` truncates at that count and its `max_steps` after that many steps; Stop terminates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from robogpt_shared.contracts.simulator import (
    Action,
    EpisodeNotStarted,
    EpisodeOver,
    GoalStatus,
    InvalidAction,
    Observation,
    ResetRequest,
    UnknownObject,
)
from robogpt_shared.geometry import decode_depth, decode_rgb, decode_segmentation

from robogpt_simulator.backends.base import MAX_FAILURES, Simulator


@dataclass(frozen=True)
class Check:
    name: str
    ok: bool
    detail: str = ""


def _obs_key(obs: Observation) -> dict:
    return obs.model_dump(exclude={"episode_id"})


def run_conformance(make_sim: Callable[[], Simulator], options: ResetRequest, seed: int = 0) -> list[Check]:
    checks: list[Check] = []

    def check(name: str, fn: Callable[[], str | None]) -> None:
        try:
            problem = fn()
        except Exception as exc:  # noqa: BLE001 - a conformance failure is reported, not raised
            problem = f"raised {type(exc).__name__}: {exc}"
        checks.append(Check(name, problem is None, problem or ""))

    def before_reset() -> str | None:
        try:
            make_sim().step(Action(action="MoveAhead"))
        except EpisodeNotStarted:
            return None
        return "step before reset did not raise EpisodeNotStarted"

    def reset_obs() -> str | None:
        obs = make_sim().reset(seed=seed, options=options)
        if not isinstance(obs, Observation):
            return f"reset returned {type(obs).__name__}"
        if not -30 <= obs.pose.horizon <= 60:
            return f"horizon {obs.pose.horizon} outside [-30, 60]"
        if options.render:
            f = obs.frames
            if f is None:
                return "render=True but no frames"
            shape = (options.frame_size, options.frame_size)
            rgb, depth = decode_rgb(f.rgb, shape), decode_depth(f.depth, shape)
            seg = decode_segmentation(f.segmentation, shape)
            if rgb.shape != (*shape, 3) or not np.all(np.isfinite(depth)) or depth.min() <= 0:
                return "frames: bad RGB shape or non-positive depth"
            if not {str(i) for i in np.unique(seg).tolist() if i} <= set(f.instance_ids):
                return "segmentation ids without an object"
        return None

    def deterministic() -> str | None:
        a = make_sim().reset(seed=seed, options=options)
        b = make_sim().reset(seed=seed, options=options)
        return None if _obs_key(a) == _obs_key(b) else "same seed, different observations"

    def rotations() -> str | None:
        sim = make_sim()
        start = sim.reset(seed=seed, options=options).pose.rotation
        results = [sim.step(Action(action="RotateRight")) for _ in range(4)]
        if not all(r.action_success for r in results):
            return "a rotation failed"
        return None if results[-1].observation.pose.rotation % 360 == start % 360 else "4 x RotateRight != identity"

    def failure_is_data() -> str | None:
        sim = make_sim()
        sim.reset(seed=seed, options=options)
        r = None
        for _ in range(7):
            r = sim.step(Action(action="LookUp"))
        if r.action_success or not r.error_message or r.observation.pose.horizon != -30:
            return "looking past -30 degrees was not a failed action at -30"
        return None if r.failures >= 1 and isinstance(r.goal, GoalStatus) else "failure not counted"

    def malformed() -> str | None:
        sim = make_sim()
        sim.reset(seed=seed, options=options)
        before = sim.state()
        for bad, exc in ((Action(action="Fly"), InvalidAction), (Action(action="PickupObject"), InvalidAction),
                         (Action(action="MoveAhead", object_id="x"), InvalidAction),
                         (Action(action="OpenObject", object_id="Nothing|+09.99|+09.99|+09.99"), UnknownObject)):
            try:
                sim.step(bad)
            except exc:
                continue
            return f"{bad.action} did not raise {exc.__name__}"
        return None if sim.state() == before else "a rejected action changed the state"

    def truncation() -> str | None:
        sim = make_sim()
        sim.reset(seed=seed, options=options)
        r = None
        for _ in range(MAX_FAILURES + 8):
            r = sim.step(Action(action="LookUp"))
            if r.truncated:
                break
        if not (r.truncated and r.failures == MAX_FAILURES and not r.terminated):
            return f"not truncated after {MAX_FAILURES} failures"
        try:
            sim.step(Action(action="RotateLeft"))
        except EpisodeOver:
            return None
        return "step after the end did not raise EpisodeOver"

    def reset_limits() -> str | None:
        sim = make_sim()
        max_failures = 3
        sim.reset(seed=seed, options=options.model_copy(update={"max_failures": max_failures}))
        r = None
        for _ in range(max_failures + 8):
            r = sim.step(Action(action="LookUp"))
            if r.truncated:
                break
        if not (r.truncated and r.failures == max_failures and not r.terminated):
            return f"max_failures={max_failures} did not truncate after {max_failures} failures"
        sim = make_sim()
        sim.reset(seed=seed, options=options.model_copy(update={"max_steps": 2}))
        results = [sim.step(Action(action="RotateRight")) for _ in range(2)]
        if results[0].truncated or not (results[1].truncated and results[1].steps == 2):
            return "max_steps=2 did not truncate after 2 steps"
        return None

    def stop() -> str | None:
        sim = make_sim()
        sim.reset(seed=seed, options=options)
        r = sim.step(Action(action="Stop"))
        return None if r.terminated and not r.truncated else "Stop did not terminate"

    for name, fn in (("step_before_reset", before_reset), ("reset_observation", reset_obs),
                     ("deterministic_for_a_seed", deterministic), ("rotations_compose", rotations),
                     ("failed_action_is_data", failure_is_data), ("malformed_action_rejected", malformed),
                     ("truncation_and_episode_over", truncation), ("truncation_at_reset_limits", reset_limits),
                     ("stop_terminates", stop)):
        check(name, fn)
    return checks


def assert_conforms(make_sim: Callable[[], Simulator], options: ResetRequest, seed: int = 0) -> None:
    failed = [c for c in run_conformance(make_sim, options, seed) if not c.ok]
    if failed:
        raise AssertionError("; ".join(f"{c.name}: {c.detail}" for c in failed))
