"""Keeps a local stack running without a person: a process of it that exits is started again, as
it was started (its `argv` and `env` in stack.json).

- The embedded Redis comes back on its own port with its own data folder, so its AOF brings the
  episodes and the queue back and every client (services, workers, a worker started by hand)
  reconnects to the address it already had.
- A service or a worker is restarted with backoff: 1 s after its first exit, doubling to 30 s
  while it keeps dying; a process that stayed up for a minute starts again from 1 s.
- A process that joined by itself (no `argv`: `robogpt worker` started by hand) is not ours to
  restart; `robogpt down` still stops it.

`robogpt up` runs this loop in the foreground; `robogpt up --detach` runs it as the stack's
`supervisor` process (`python -m robogpt_cli.supervise HOME`), which `robogpt down` stops first.
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from robogpt_cli.launcher import locked, pid_alive, spawn
from robogpt_shared.stack_state import StackState

FIRST_DELAY_S = 1.0
MAX_DELAY_S = 30.0
STABLE_S = 60.0


@dataclass
class Backoff:
    delay: float = FIRST_DELAY_S
    due: float | None = None  # when the next start may happen
    started: float = 0.0


def step(home: Path, backoff: dict[str, Backoff], now: float,
         on_restart: Callable[[str, int], None] | None = None) -> bool:
    """One look at the stack: restarts what is due; False once the stack is gone (down ran)."""
    with locked(home):
        state = StackState.load(home)
        if state is None:
            return False
        changed = False
        for info in state.processes:
            if not info.argv or pid_alive(info.pid):
                continue
            b = backoff.setdefault(info.name, Backoff())
            if b.started and now - b.started >= STABLE_S:
                b.delay = FIRST_DELAY_S
            if b.due is None:  # just seen dead: wait out the delay
                b.due = now + b.delay
                continue
            if now < b.due:
                continue
            info.pid = spawn(info.argv, info.env, info.log)
            b.started, b.due, b.delay = now, None, min(MAX_DELAY_S, b.delay * 2)
            changed = True
            if on_restart is not None:
                on_restart(info.name, info.pid)
        if changed:
            state.save(home)
    return True


def supervise(home: Path, stop: Callable[[], bool], *, interval: float = 0.5,
              on_restart: Callable[[str, int], None] | None = None) -> None:
    backoff: dict[str, Backoff] = {}
    while not stop() and step(home, backoff, time.monotonic(), on_restart):
        time.sleep(interval)


def main() -> None:
    home = Path(sys.argv[1]).resolve()
    stopping = {"now": False}

    def _stop(*_: object) -> None:
        stopping["now"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    supervise(home, lambda: stopping["now"],
              on_restart=lambda name, pid: print(f"restarted {name} as pid {pid}", flush=True))


if __name__ == "__main__":
    main()
