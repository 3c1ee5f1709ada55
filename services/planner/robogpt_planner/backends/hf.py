"""`hf`: any local transformers causal-LM checkpoint, optionally with a peft LoRA adapter on top.

For a Llama-7B RoboPlanner fine-tune: `PLANNER_HF_MODEL_PATH=/models/llama-7b-roboplanner` (a full
checkpoint) or `PLANNER_HF_MODEL_PATH=/models/llama-7b` + `PLANNER_HF_ADAPTER_PATH=/models/lora`.
Nothing is downloaded (`local_files_only`). The prompt is the plain-text format of `prompt.py`;
decoding is greedy unless the request's `options.temperature` > 0. Generation runs in a worker
thread, one request at a time (one model, one device).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest
from robogpt_shared.kit.errors import ServiceError

from robogpt_planner.backends.base import BackendPlan, plan_each
from robogpt_planner.backends.from_subgoals import matcher, plan_from_answer
from robogpt_planner.match import Matcher
from robogpt_planner.prompt import text_prompt
from robogpt_planner.settings import PlannerSettings


class HFBackend:
    name = "hf"

    def __init__(self, settings: PlannerSettings, matcher: Matcher, warm_matcher=None) -> None:
        self.path = settings.hf_model_path
        self.adapter = settings.hf_adapter_path
        self.device = settings.hf_device
        self.dtype = settings.hf_dtype
        self.model = str(self.path) if self.path else "unset"
        self._matcher = matcher
        self._warm_matcher = warm_matcher
        self._lm: Any = None
        self._tokenizer: Any = None
        self._error: str | None = None
        self._lock = threading.Lock()

    async def warmup(self) -> None:
        problem = self._check_paths()
        if problem:
            self._error = problem
            raise BackendUnavailable(problem)
        try:
            await asyncio.to_thread(self._load)
        except (OSError, ValueError, ImportError, RuntimeError) as exc:
            self._error = f"cannot load {self.path}: {exc}"
            raise BackendUnavailable(self._error) from exc
        if self._warm_matcher:
            await asyncio.to_thread(self._warm_matcher)

    def _check_paths(self) -> str | None:
        if self.path is None:
            return "PLANNER_HF_MODEL_PATH is not set"
        if not Path(self.path).is_dir():
            return f"hf model path {self.path} does not exist"
        if self.adapter is not None and not Path(self.adapter).is_dir():
            return f"hf adapter path {self.adapter} does not exist"
        return None

    def _load(self) -> None:
        import torch
        from transformers import AutoModelForCausalLM, AutoTokenizer

        name = self.dtype if self.dtype != "auto" else ("float16" if self.device.startswith("cuda") else "float32")
        tokenizer = AutoTokenizer.from_pretrained(self.path, local_files_only=True)
        lm = AutoModelForCausalLM.from_pretrained(self.path, local_files_only=True, dtype=getattr(torch, name))
        if self.adapter is not None:
            from peft import PeftModel

            lm = PeftModel.from_pretrained(lm, str(self.adapter), local_files_only=True)
            self.model = f"{self.path}+lora:{self.adapter}"
        lm.to(self.device).eval()
        self._tokenizer, self._lm = tokenizer, lm

    def is_ready(self) -> bool:
        return self._lm is not None

    def not_ready_reason(self) -> str | None:
        return None if self._lm is not None else (self._error or "loading")

    def _generate(self, prompt: str, max_new_tokens: int, temperature: float) -> str:
        import torch

        tok = self._tokenizer
        inputs = tok(prompt, return_tensors="pt").to(self.device)
        sampling: dict[str, Any] = {"do_sample": temperature > 0}
        if temperature > 0:
            sampling["temperature"] = temperature
        pad = tok.pad_token_id if tok.pad_token_id is not None else tok.eos_token_id
        with self._lock, torch.inference_mode():
            out = self._lm.generate(**inputs, max_new_tokens=max_new_tokens, pad_token_id=pad, **sampling)
        return tok.decode(out[0, inputs["input_ids"].shape[1]:], skip_special_tokens=True)

    async def plan(self, request: PlanRequest) -> BackendPlan:
        if self._lm is None:
            raise BackendUnavailable(self.not_ready_reason() or "not ready")
        options = request.options
        answer = await asyncio.to_thread(
            self._generate,
            text_prompt(request),
            options.max_new_tokens if options else 256,
            options.temperature if options else 0.0,
        )
        return plan_from_answer(answer, self._matcher)

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        return await plan_each(self, requests)


def create(settings: PlannerSettings) -> HFBackend:
    """The registry's factory (robogpt_planner.registry)."""
    return HFBackend(settings, *matcher(settings))
