"""Typed HTTP clients: one per service (for the stack's own use), and `RoboGPT` / `AsyncRoboGPT`,
the client for people (robogpt_shared.clients.robogpt), importable from here.

The user-facing names load on first use, so importing one service's client loads nothing else."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from robogpt_shared.clients.robogpt import AsyncRoboGPT, EpisodeEvent, EpisodeWaitTimeout, RoboGPT

__all__ = ["AsyncRoboGPT", "EpisodeEvent", "EpisodeWaitTimeout", "RoboGPT"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from robogpt_shared.clients import robogpt  # noqa: PLC0415 - loaded on first use

        return getattr(robogpt, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
