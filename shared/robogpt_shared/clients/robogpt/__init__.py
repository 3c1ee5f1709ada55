"""The Python client of a RoboGPT stack: `AsyncRoboGPT` (asyncio) and `RoboGPT` (synchronous).

    from robogpt_shared.clients import RoboGPT

    # the stack `robogpt up` runs here; elsewhere: RoboGPT("http://host:8000", api_token="...")
    with RoboGPT.from_stack() as robo:
        plan = robo.plan("Put the soap bottle in the cabinet under the sink.")
        created = robo.episodes.create(
            "Put the soap bottle in the cabinet under the sink.",
            trajectory="valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/"
                       "trial_T20190908_110131_524518")
        for event in robo.episodes.follow(created.episode_id):
            print(event.type, event.data)
        episode = robo.episodes.wait(created.episode_id, timeout=300)

Episodes go to the orchestrator (its public API; `api_token`, else `ORCHESTRATOR_API_TOKEN`, is sent
as `Authorization: Bearer`). The orchestrator does not plan on request, so `plan()` asks the planner
service (`planner_url`, default `http://127.0.0.1:8001`, the local stack's port), an internal service
that answers only with the stack's token in `X-Internal-Token` (`internal_token`, else
`ROBOGPT_INTERNAL_TOKEN`). `from_stack()` takes both addresses and the token from a stack that
`robogpt up` runs (its `stack.json`).

Every call answers a typed model of robogpt_shared.contracts, and every error envelope comes back as
its `ServiceError` class (`UnknownTask`, `TaskPathRefused`, `Unauthorized`, `EpisodeNotFound`, ...);
a value the contract refuses is `InvalidInput` before anything is sent. Reads are retried with
backoff (connection errors, 502/503/504); a create is retried too, under one `Idempotency-Key` per
call (made here unless given), so a retried create never makes two episodes. `follow()` resumes a
dropped event stream with `Last-Event-ID`; `wait()` follows the events and falls back to polling.

`RoboGPT` runs an `AsyncRoboGPT` on its own event loop in a background thread, so it works the same
in a script and inside a running loop (a Jupyter notebook).
"""

from robogpt_shared.clients.robogpt.aio import AsyncEpisodes, AsyncRoboGPT
from robogpt_shared.clients.robogpt.stream import EpisodeEvent, EpisodeWaitTimeout
from robogpt_shared.clients.robogpt.sync import Episodes, RoboGPT
from robogpt_shared.contracts.episode import EpisodeNotFound
from robogpt_shared.contracts.orchestrator import (
    EpisodeFinished,
    IdempotencyKeyReused,
    InvalidTask,
    TaskPathRefused,
    UnknownPlannerBackend,
    UnknownTask,
)
from robogpt_shared.contracts.planner import UnknownBackend
from robogpt_shared.kit.errors import (
    InvalidInput,
    ServiceError,
    Timeout,
    Unauthorized,
    Unavailable,
    UpstreamError,
)

__all__ = [
    "AsyncEpisodes",
    "AsyncRoboGPT",
    "EpisodeEvent",
    "EpisodeWaitTimeout",
    "Episodes",
    "RoboGPT",
    # the errors a caller most often catches (every ServiceError subclass can come back)
    "EpisodeFinished",
    "EpisodeNotFound",
    "IdempotencyKeyReused",
    "InvalidInput",
    "InvalidTask",
    "ServiceError",
    "TaskPathRefused",
    "Timeout",
    "Unauthorized",
    "Unavailable",
    "UnknownBackend",
    "UnknownPlannerBackend",
    "UnknownTask",
    "UpstreamError",
]
