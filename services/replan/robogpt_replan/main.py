"""`create_app(settings)`: the Re-Plan FastAPI app (run with `uvicorn --factory`)."""

from __future__ import annotations

from fastapi import FastAPI

from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_replan import __version__
from robogpt_replan.api import build_router
from robogpt_replan.backends import EmbeddingMatcher, LLMStrategy
from robogpt_replan.embedder import SentenceEmbedder
from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings


def build_service(settings: ReplanSettings) -> ReplanService:
    embedder = SentenceEmbedder(settings.model_path, threads=settings.torch_threads, cache_size=settings.text_cache_size)
    matcher = EmbeddingMatcher(embedder)
    llm = None
    if settings.llm_base_url:
        llm = LLMStrategy(
            matcher,
            base_url=settings.llm_base_url,
            model=settings.llm_model,
            api_key=settings.llm_api_key,
            timeout_s=settings.llm_timeout_s,
        )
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
