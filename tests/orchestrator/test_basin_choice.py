"""Navigate SinkBasin prefers a basin with a faucet sighted beside it: ALFRED's clean rule washes what
the basin nearest the toggled faucet holds, and a bathtub basin can carry the SinkBasin type."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from robogpt_orchestrator.agent.body import Sighting
from robogpt_orchestrator.agent.skills import Skills

BATHTUB = Sighting("SinkBasin", "Bathtub|-01.28|+00.28|-02.53|SinkBasin", (-1.28, 0.28, -2.53), 1)
SINK = Sighting("SinkBasin", "Sink|-02.27|+00.00|-01.52|SinkBasin", (-2.27, 0.0, -1.52), 2)
FAUCET = Sighting("Faucet", "Faucet|-02.45|+00.94|-01.52", (-2.45, 0.94, -1.52), 3)


@dataclass
class _Body:
    """What Skills.navigate reads of the body: sightings nearest the agent first, nothing in view."""
    at: tuple[float, float]
    sightings: list[Sighting] = field(default_factory=list)

    def known(self, object_type, exclude=frozenset()):
        own = [s for s in self.sightings if s.object_type == object_type and s.object_id not in exclude]
        return sorted(own, key=lambda s: math.hypot(s.xyz[0] - self.at[0], s.xyz[2] - self.at[1]))

    def visible(self, object_type):
        return []


async def _first_walked_to(sightings: list[Sighting]) -> str:
    skills = Skills(_Body(at=(-1.0, -1.5), sightings=sightings))  # nearer the bathtub than the sink
    walked = []

    async def go_to(s):
        walked.append(s.object_id)
        return True

    skills.go_to = go_to
    assert await skills.navigate("SinkBasin")
    return walked[0]


async def test_the_basin_beside_a_sighted_faucet_comes_first():
    assert await _first_walked_to([BATHTUB, SINK, FAUCET]) == SINK.object_id


async def test_with_no_faucet_sighted_the_nearest_basin_comes_first():
    assert await _first_walked_to([BATHTUB, SINK]) == BATHTUB.object_id
