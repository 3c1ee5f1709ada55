"""Backend by name (settings.backend), from the kit's registry; an unknown name is an error, never None.

`SIMULATORS` lists every backend, installed or not (`GET /backends`); each entry's factory is a
`Simulator` class called as `cls(trajectories_dir=..., episode_id=...)`.
"""

from __future__ import annotations

from collections.abc import Callable

from robogpt_shared.kit.errors import Unavailable
from robogpt_shared.kit.registry import BackendMissing, Registry

from robogpt_simulator.backends.base import Simulator
from robogpt_simulator.settings import SimulatorSettings

SIMULATORS: Registry[Simulator] = Registry("simulator")
SIMULATORS.register("builtin", "robogpt_simulator.backends.builtin:BuiltinSimulator",
                    summary="ALFRED floor plans and rules in pure Python, rendered from boxes")
SIMULATORS.register("ai2thor", "robogpt_simulator.backends.thor:ThorSimulator", requires=("ai2thor",),
                    summary="AI2-THOR's Unity simulator (the ai2thor extra, a GPU and an X server)")

BACKENDS = tuple(SIMULATORS.names())


def simulator_factory(settings: SimulatorSettings, registry: Registry[Simulator] = SIMULATORS,
                      ) -> Callable[[str], Simulator]:
    """A new simulator per episode id. Resolved at once, so an unknown name fails at startup
    (`UnknownBackendName`, a ValueError). A backend that is not installed here is the stand-in
    habitat-lab uses for a missing simulator: the service starts, `/backends` says why, and every
    reset answers 503 `unavailable` with the reason."""
    try:
        cls = registry.factory(settings.backend)
    except BackendMissing as exc:
        reason = str(exc)

        def missing(episode_id: str) -> Simulator:
            raise Unavailable(reason, detail={"backend": settings.backend})

        return missing
    return lambda episode_id: cls(trajectories_dir=settings.trajectories_dir, episode_id=episode_id)
