"""`hf`: any local transformers causal-LM checkpoint, optionally with a peft LoRA adapter on top.

For a Llama-7B RoboPlanner fine-tune: `PLANNER_HF_MODEL_PATH=/models/llama-7b-roboplanner` (a full
checkpoint) or `PLANNER_HF_MODEL_PATH=/models/llama-7b` + `PLANNER_HF_ADAPTER_PATH=/models/lora`
(what `robogpt train planner --lora --out /models/lora` writes). Nothing is downloaded
(`local_files_only`).

The prompt is the plain-text format of `prompt.py`. A tokenizer with a chat template (an instruct
model) gets that text as the user's message, rendered by its template with the generation prompt;
`prompt_ids` / `target_ids` below are the one definition of the token sequences, used here and by
LoRA training (robogpt_planner.training.lora), so a model is asked what it was trained on.

Decoding is greedy unless the request's `options.temperature` > 0. Generation runs in a worker
thread, one call at a time (one model, one device). `/plan/batch` (and concurrent `/plan` requests,
which the service micro-batches) is one left-padded `generate` call per group of requests with the
same options, up to `GENERATE_BATCH` prompts; `/plan` is the same path with a batch of one.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest
from robogpt_shared.kit.errors import ServiceError

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.backends.from_subgoals import matcher, plan_from_answer
from robogpt_planner.match import Matcher
from robogpt_planner.prompt import text_prompt, text_target
from robogpt_planner.settings import PlannerSettings

GENERATE_BATCH = 32  # prompts per generate call (bounds the padded batch's memory)


def uses_chat_template(tokenizer: Any) -> bool:
    return bool(getattr(tokenizer, "chat_template", None))


def _messages(request: PlanRequest) -> list[dict[str, str]]:
    return [{"role": "user", "content": text_prompt(request)}]


def prompt_text(tokenizer: Any, request: PlanRequest) -> str:
    """What the model reads: the plain-text prompt, or the chat template's rendering of it as the
    user's turn followed by the assistant's generation prompt."""
    if uses_chat_template(tokenizer):
        return tokenizer.apply_chat_template(_messages(request), add_generation_prompt=True, tokenize=False)
    return text_prompt(request)


def prompt_ids(tokenizer: Any, request: PlanRequest) -> list[int]:
    # a chat template writes its special tokens (BOS, role markers) into the text itself
    return list(tokenizer(prompt_text(tokenizer, request),
                          add_special_tokens=not uses_chat_template(tokenizer))["input_ids"])


def target_ids(tokenizer: Any, request: PlanRequest, plan: Sequence[PlanStep]) -> list[int]:
    """What the model should write after `prompt_ids` for `plan`: the subgoal lines, then the
    chat template's end of the assistant's turn (with a template) or the EOS token."""
    target = text_target(list(plan))
    if uses_chat_template(tokenizer):
        messages = _messages(request)
        head = tokenizer.apply_chat_template(messages, add_generation_prompt=True, tokenize=False)
        full = tokenizer.apply_chat_template([*messages, {"role": "assistant", "content": target.strip()}],
                                             tokenize=False)
        if full.startswith(head):
            return list(tokenizer(full[len(head):], add_special_tokens=False)["input_ids"])
    eos = [tokenizer.eos_token_id] if tokenizer.eos_token_id is not None else []
    return list(tokenizer(target, add_special_tokens=False)["input_ids"]) + eos


def pad_token_id(tokenizer: Any) -> int:
    if tokenizer.pad_token_id is not None:
        return tokenizer.pad_token_id
    return tokenizer.eos_token_id if tokenizer.eos_token_id is not None else 0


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

    def _generate(self, prompts: Sequence[list[int]], max_new_tokens: int, temperature: float) -> list[str]:
        """One `generate` call over left-padded prompts; the text each one continued with."""
        import torch

        tok = self._tokenizer
        pad = pad_token_id(tok)
        width = max(len(p) for p in prompts)
        ids = torch.tensor([[pad] * (width - len(p)) + p for p in prompts], device=self.device)
        mask = torch.tensor([[0] * (width - len(p)) + [1] * len(p) for p in prompts], device=self.device)
        sampling: dict[str, Any] = {"do_sample": temperature > 0}
        if temperature > 0:
            sampling["temperature"] = temperature
        with self._lock, torch.inference_mode():
            out = self._lm.generate(input_ids=ids, attention_mask=mask, max_new_tokens=max_new_tokens,
                                    pad_token_id=pad, **sampling)
        return [tok.decode(row[width:], skip_special_tokens=True) for row in out]

    def _answers(self, requests: Sequence[PlanRequest]) -> list[str]:
        """The model's answer to each request, in order: requests with the same options go
        together, shortest prompts first, `GENERATE_BATCH` at a time."""
        prompts = [prompt_ids(self._tokenizer, r) for r in requests]
        groups: dict[tuple[int, float], list[int]] = {}
        for i, r in enumerate(requests):
            options = r.options
            key = (options.max_new_tokens, options.temperature) if options else (256, 0.0)
            groups.setdefault(key, []).append(i)
        answers = [""] * len(requests)
        for (max_new_tokens, temperature), members in groups.items():
            members.sort(key=lambda i: len(prompts[i]))
            for start in range(0, len(members), GENERATE_BATCH):
                chunk = members[start : start + GENERATE_BATCH]
                texts = self._generate([prompts[i] for i in chunk], max_new_tokens, temperature)
                for i, text in zip(chunk, texts, strict=True):
                    answers[i] = text
        return answers

    async def plan(self, request: PlanRequest) -> BackendPlan:
        result = (await self.plan_batch([request]))[0]
        if isinstance(result, ServiceError):
            raise result
        return result

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        if self._lm is None:
            return [BackendUnavailable(self.not_ready_reason() or "not ready")] * len(requests)
        answers = await asyncio.to_thread(self._answers, requests)
        out: list[BackendPlan | ServiceError] = []
        for answer in answers:
            try:
                out.append(plan_from_answer(answer, self._matcher))
            except ServiceError as exc:
                out.append(exc)
        return out


def create(settings: PlannerSettings) -> HFBackend:
    """The registry's factory (robogpt_planner.registry)."""
    return HFBackend(settings, *matcher(settings))
