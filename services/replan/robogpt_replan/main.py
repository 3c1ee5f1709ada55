"""`create_app(settings)`: the Re-Plan FastAPI app (run with `uvicorn --factory`)."""

from __future__ import annotations

from fastapi import FastAPI

from robogpt_shared.contracts.replan import ReplanStrategy
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_shared.kit.registry import Registry
from robogpt_replan import __version__
from robogpt_replan.api import build_router
from robogpt_replan.backends import STRATEGIES, ReplanBackend
from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings


def build_service(settings: ReplanSettings, registry: Registry[ReplanBackend] = STRATEGIES) -> ReplanService:
    """The embedding matcher (every strategy ranks with it), the llm strategy when an endpoint is
    configured, and `settings.strategy` as the default (an unregistered one: UnknownBackendName)."""
    registry.entry(settings.strategy.value)
    matcher = registry.build(ReplanStrategy.EMBEDDING.value, settings)
    llm = registry.build(ReplanStrategy.LLM.value, settings, matcher=matcher) if settings.llm_base_url else None
    return ReplanService(matcher, threshold=settings.threshold, strategy=settings.strategy, llm=llm)


def create_app(settings: ReplanSettings | None = None) -> FastAPI:
    settings = settings or ReplanSettings()
    service = build_service(settings)

    async def embeddings_check() -> None:
        service.ready_check()

    return create_service_app(
        name="replan",
        version=__version__,
        settings=settings,
        routers=[build_router(service)],
        readiness=[ReadinessCheck("ontology_embeddings", embeddings_check)],
        startup=service.warmup,
        shutdown=service.aclose,
        description="Re-Plan: replace a target the robot cannot find with the most similar confirmed object.",
    )
