"""The episode limits every backend shares (ALFRED's eval: 1000 steps, 10 failed actions; Stop ends).

One small object, used by each backend's `step`, so the rule lives in one place (Gymnasium keeps
such rules in wrappers): `check_open()` before acting, `record(ok, stop)` after. The simulator alone
owns these limits: a reset may ask for tighter ones (`ResetRequest.max_steps`, `max_failures`, at
most ALFRED's), and every backend builds its `EpisodeLimits` from them.
"""

from __future__ import annotations

from dataclasses import dataclass

from robogpt_shared.contracts.simulator import EpisodeOver

MAX_STEPS = 1000
MAX_FAILURES = 10


@dataclass
class EpisodeLimits:
    max_steps: int = MAX_STEPS
    max_failures: int = MAX_FAILURES
    steps: int = 0
    failures: int = 0
    terminated: bool = False
    truncated: bool = False

    def check_open(self) -> None:
        if self.terminated or self.truncated:
            raise EpisodeOver("the episode has ended; reset to start another",
                              detail={"terminated": self.terminated, "truncated": self.truncated})

    def record(self, ok: bool, stop: bool) -> None:
        self.steps += 1
        self.failures += not ok
        self.terminated = self.terminated or stop
        if self.steps >= self.max_steps or self.failures >= self.max_failures:
            self.truncated = not self.terminated


class LimitCounters:
    """The Simulator protocol's counters, read from the backend's `limits` (one EpisodeLimits)."""

    limits: EpisodeLimits

    @property
    def steps(self) -> int:
        return self.limits.steps

    @property
    def failures(self) -> int:
        return self.limits.failures

    @failures.setter
    def failures(self, value: int) -> None:
        self.limits.failures = value

    @property
    def terminated(self) -> bool:
        return self.limits.terminated

    @property
    def truncated(self) -> bool:
        return self.limits.truncated
