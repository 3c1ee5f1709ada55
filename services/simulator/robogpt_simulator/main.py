"""`create_app(settings)`: the simulator FastAPI app (`uvicorn --factory robogpt_simulator.main:create_app`)."""

from __future__ import annotations

from fastapi import FastAPI
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck

from robogpt_simulator import __version__
from robogpt_simulator.api import build_router
from robogpt_simulator.backends.registry import simulator_factory
from robogpt_simulator.service import SimulatorService
from robogpt_simulator.settings import SimulatorSettings


def build_service(settings: SimulatorSettings) -> SimulatorService:
    return SimulatorService(simulator_factory(settings), trajectories_dir=settings.trajectories_dir,
                            max_episodes=settings.max_episodes, lease_s=settings.lease_s,
                            backend=settings.backend)


def create_app(settings: SimulatorSettings | None = None) -> FastAPI:
    settings = settings or SimulatorSettings()
    service = build_service(settings)
    return create_service_app(
        name="simulator",
        version=__version__,
        settings=settings,
        routers=[build_router(service)],
        readiness=[ReadinessCheck("trajectories", service.ready)],
        description="Built-in household simulator: ALFRED floor plans, AI2-THOR actions, egocentric frames.",
    )

