"""`create_app(settings)`: the planner FastAPI app (run with `uvicorn --factory robogpt_planner.main:create_app`)."""

from __future__ import annotations

from fastapi import FastAPI
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck

from robogpt_planner import __version__
from robogpt_planner.api import build_router
from robogpt_planner.registry import build_backends
from robogpt_planner.service import FALLBACK, PlannerService
from robogpt_planner.settings import PlannerSettings


def build_service(settings: PlannerSettings) -> PlannerService:
    backends = build_backends(settings)
    default = settings.default_backend if settings.default_backend in backends else FALLBACK
    return PlannerService(backends, default=default, micro_batch=settings.micro_batch)


def create_app(settings: PlannerSettings | None = None) -> FastAPI:
    settings = settings or PlannerSettings()
    service = build_service(settings)
    app = create_service_app(
        name="planner",
        version=__version__,
        settings=settings,
        routers=[build_router(service)],
        readiness=[ReadinessCheck("default_backend", service.ready)],
        startup=service.warmup,
        shutdown=service.aclose,
        description="RoboPlanner: instruction → free-text subgoals → canonical plan, behind swappable backends.",
    )
    app.state.metrics_registry.register(service.metrics)  # planner_plans_total, planner_backend_seconds
    return app
