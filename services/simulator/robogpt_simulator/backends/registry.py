"""Backend by name (settings.backend); an unknown name is an error, never None."""

from __future__ import annotations

from collections.abc import Callable

from robogpt_simulator.backends.base import Simulator
from robogpt_simulator.settings import SimulatorSettings

BACKENDS = ("builtin", "ai2thor")


def simulator_factory(settings: SimulatorSettings) -> Callable[[str], Simulator]:
    if settings.backend == "builtin":
        from robogpt_simulator.backends.builtin import BuiltinSimulator

        return lambda episode_id: BuiltinSimulator(trajectories_dir=settings.trajectories_dir, episode_id=episode_id)
    if settings.backend == "ai2thor":
        from robogpt_simulator.backends.thor import ThorSimulator

        return lambda episode_id: ThorSimulator(trajectories_dir=settings.trajectories_dir, episode_id=episode_id)
    raise ValueError(f"unknown simulator backend {settings.backend!r}; known: {', '.join(BACKENDS)}")
