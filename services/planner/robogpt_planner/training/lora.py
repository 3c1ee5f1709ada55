"""LoRA fine-tuning of an HF causal LM on the planning dataset (the `hf` backend's text format).

Each example becomes `prompt_ids(request) + target_ids(request, plan)` (robogpt_planner.backends.hf:
the plain-text prompt, or the tokenizer's chat template where it has one, exactly as the backend
asks); the loss is cross-entropy on the target tokens only. An example longer than `max_tokens` is
left out (counted in training.json), never cut. Micro-batches group examples of similar length.

The loop is transformers' `Trainer`: AdamW, warm-up then cosine / linear decay, gradient
accumulation, bf16 / fp16 autocast, a checkpoint every `save_steps` optimizer steps in
`<out>/checkpoints/` (optimizer, schedule, RNG and data position), resumed from the last one, and
data-parallel training when started by `torchrun` / `accelerate launch` (one process per GPU,
`batch_size` per GPU). The adapter is saved with peft's `save_pretrained`
(adapter_config.json + adapter_model.safetensors) in `out`, so the `hf` backend loads it with
PLANNER_HF_MODEL_PATH=<base> PLANNER_HF_ADAPTER_PATH=<out>. `out` must be a folder of the user's,
never inside the planner package (its `weights/` hold the robo model).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import PlanRequest

import robogpt_planner
from robogpt_planner.backends.hf import pad_token_id, prompt_ids, target_ids

PACKAGE_DIR = Path(robogpt_planner.__file__).resolve().parent
SCHEDULES = {"cosine": "cosine", "linear": "linear", "constant": "constant_with_warmup"}  # ours: transformers'
DEVICES = ("auto", "cpu", "cuda")
DTYPES = ("auto", "float32", "bfloat16", "float16")


@dataclass(frozen=True)
class LoraConfig:
    seed: int = 0
    epochs: int = 1
    lr: float = 2e-4
    schedule: str = "cosine"  # after warm-up: cosine or linear decay to 0, or constant
    warmup: float = 0.03  # share of the optimizer steps spent warming up
    rank: int = 8
    alpha: int = 16
    dropout: float = 0.05
    batch_size: int = 8  # per device
    grad_accum: int = 4  # micro-batches per optimizer step
    max_tokens: int = 768  # the dataset's longest are ~500 word pieces
    max_steps: int | None = None  # optimizer steps; None: all epochs
    save_steps: int = 200
    device: str = "auto"  # auto: cuda when torch sees a GPU
    dtype: str = "auto"  # auto: bfloat16 on a GPU that has it, float16 on one that has not, float32 on CPU
    threads: int = 1  # torch threads on CPU
    target_modules: tuple[str, ...] | None = None  # None: peft's default for the architecture

    def __post_init__(self) -> None:
        for name, value, allowed in (("schedule", self.schedule, SCHEDULES), ("device", self.device, DEVICES),
                                     ("dtype", self.dtype, DTYPES)):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(allowed)}, not {value!r}")
        if self.batch_size < 1 or self.grad_accum < 1 or not 0 <= self.warmup < 1:
            raise ValueError("batch_size and grad_accum must be >= 1, warmup in [0, 1)")


def lora_request(row: dict) -> tuple[PlanRequest, list[PlanStep]]:
    """The request and the plan of one dataset row."""
    request = PlanRequest(instruction=row["instruction"], prefix=row.get("prefix"), steps=row.get("steps") or None)
    return request, [PlanStep.parse(s) for s in row["plan"]]


def check_out_dir(out_dir: str | Path) -> Path:
    out = Path(out_dir).resolve()
    if out == PACKAGE_DIR or PACKAGE_DIR in out.parents:
        raise ValueError(f"{out_dir} is inside the planner package ({PACKAGE_DIR}): give a folder of your own")
    return out


def resolve_device(cfg: LoraConfig) -> tuple[str, str]:
    """(device, dtype) with "auto" settled."""
    import torch

    cuda = torch.cuda.is_available()
    device = ("cuda" if cuda else "cpu") if cfg.device == "auto" else cfg.device
    if device == "cuda" and not cuda:
        raise ValueError("device cuda, but torch sees no GPU (a CPU build of torch, or no driver)")
    if cfg.dtype != "auto":
        return device, cfg.dtype
    if device == "cpu":
        return device, "float32"
    return device, "bfloat16" if torch.cuda.is_bf16_supported() else "float16"


def _by_length(arguments: type) -> dict[str, Any]:
    """Micro-batches of similar lengths (little padding: the examples run from ~40 to ~500 tokens);
    the option's name changed in transformers 5."""
    if "train_sampling_strategy" in arguments.__dataclass_fields__:
        return {"train_sampling_strategy": "group_by_length"}
    return {"group_by_length": True}


def optimizer_steps(examples: int, cfg: LoraConfig, world_size: int = 1) -> int:
    """Optimizer steps of the run: per epoch, the micro-batches of one process / grad_accum."""
    micro = math.ceil(examples / (cfg.batch_size * world_size))
    total = math.ceil(micro / cfg.grad_accum) * cfg.epochs
    return total if cfg.max_steps is None else min(cfg.max_steps, total)


class _Examples:
    """Tokenized (input_ids, labels) pairs, labels -100 over the prompt; a map-style dataset."""

    def __init__(self, rows: list[dict], tokenizer: Any, max_tokens: int) -> None:
        self.items: list[dict[str, list[int]]] = []
        self.too_long = 0
        for row in rows:
            request, plan = lora_request(row)
            p, t = prompt_ids(tokenizer, request), target_ids(tokenizer, request, plan)
            if len(p) + len(t) > max_tokens:
                self.too_long += 1
                continue
            self.items.append({"input_ids": p + t, "labels": [-100] * len(p) + t})

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict[str, list[int]]:
        return self.items[i]


class _Collate:
    """Right-pads a micro-batch to its longest example."""

    def __init__(self, pad_id: int) -> None:
        self.pad_id = pad_id

    def __call__(self, items: list[dict[str, list[int]]]) -> dict[str, Any]:
        import torch

        width = max(len(i["input_ids"]) for i in items)
        return {
            "input_ids": torch.tensor([i["input_ids"] + [self.pad_id] * (width - len(i["input_ids"])) for i in items]),
            "attention_mask": torch.tensor([[1] * len(i["input_ids"]) + [0] * (width - len(i["input_ids"]))
                                            for i in items]),
            "labels": torch.tensor([i["labels"] + [-100] * (width - len(i["labels"])) for i in items]),
        }


def train_lora(dataset: str | Path, base_model: str | Path, out_dir: str | Path, cfg: LoraConfig = LoraConfig(),
               progress: Callable[[int, int, float], None] | None = None, resume: bool = True) -> dict:
    """Train, save the adapter in `out_dir`; `progress(step, total, loss)` after each optimizer
    step of this run (on the main process). With `resume`, continue from the last checkpoint in
    `out_dir/checkpoints` (none there: from step 0); without it, refuse if there is one."""
    import torch
    from peft import LoraConfig as PeftLoraConfig
    from peft import get_peft_model
    from transformers import (
        AutoModelForCausalLM,
        AutoTokenizer,
        Trainer,
        TrainerCallback,
        TrainingArguments,
        set_seed,
    )
    from transformers.trainer_callback import PrinterCallback, ProgressCallback
    from transformers.trainer_utils import get_last_checkpoint

    out = check_out_dir(out_dir)
    checkpoints = out / "checkpoints"
    last = get_last_checkpoint(str(checkpoints)) if checkpoints.is_dir() else None
    if last is not None and not resume:
        raise ValueError(f"{checkpoints} holds a checkpoint of an earlier run: resume it, or remove the folder")
    device, dtype = resolve_device(cfg)
    if device == "cpu":
        torch.set_num_threads(cfg.threads)
    tok = AutoTokenizer.from_pretrained(str(base_model), local_files_only=True)
    rows = [json.loads(line) for line in Path(dataset).read_text(encoding="utf-8").splitlines() if line.strip()]
    data = _Examples(rows, tok, cfg.max_tokens)
    if not len(data):
        raise ValueError(f"no example of {dataset} fits in {cfg.max_tokens} tokens")

    args = TrainingArguments(
        output_dir=str(checkpoints), seed=cfg.seed, learning_rate=cfg.lr, lr_scheduler_type=SCHEDULES[cfg.schedule],
        per_device_train_batch_size=cfg.batch_size, gradient_accumulation_steps=cfg.grad_accum,
        max_steps=1, weight_decay=0.0, use_cpu=device == "cpu", bf16=dtype == "bfloat16", fp16=dtype == "float16",
        save_strategy="steps", save_steps=cfg.save_steps, save_total_limit=2, logging_steps=1,
        report_to="none", disable_tqdm=True, remove_unused_columns=False, dataloader_num_workers=0,
        ddp_find_unused_parameters=False, **_by_length(TrainingArguments),
    )
    # the step count (hence the schedule) is ours, the same for every transformers version
    args.max_steps = optimizer_steps(len(data), cfg, args.world_size)
    args.warmup_steps = math.ceil(cfg.warmup * args.max_steps)

    set_seed(cfg.seed)  # the adapter's initialisation
    lm = AutoModelForCausalLM.from_pretrained(str(base_model), local_files_only=True, dtype=getattr(torch, dtype))
    peft_cfg = PeftLoraConfig(r=cfg.rank, lora_alpha=cfg.alpha, lora_dropout=cfg.dropout, task_type="CAUSAL_LM",
                              target_modules=list(cfg.target_modules) if cfg.target_modules else None)
    model = get_peft_model(lm, peft_cfg)

    class Progress(TrainerCallback):
        def on_log(self, args, state, control, logs=None, **kwargs):
            if progress is not None and state.is_world_process_zero and logs and "loss" in logs:
                progress(state.global_step, state.max_steps, float(logs["loss"]))

    trainer = Trainer(model=model, args=args, train_dataset=data, data_collator=_Collate(pad_token_id(tok)),
                      callbacks=[Progress()])
    trainer.remove_callback(PrinterCallback)
    trainer.remove_callback(ProgressCallback)
    result = trainer.train(resume_from_checkpoint=last)
    trainer.save_model(str(out))  # the adapter only (peft), on the main process
    losses = [h["loss"] for h in trainer.state.log_history if "loss" in h]
    info = {
        "base_model": str(base_model), "steps": trainer.state.global_step,
        "resumed_from": int(Path(last).name.split("-")[-1]) if last else 0,
        "final_loss": losses[-1] if losses else float("nan"), "train_loss": result.training_loss,
        "examples": len(data), "too_long": data.too_long, "world_size": args.world_size,
        "device": device, "dtype": dtype, "chat_template": bool(getattr(tok, "chat_template", None)),
        "trainable_parameters": sum(p.numel() for p in model.parameters() if p.requires_grad),
        "config": asdict(cfg),
    }
    if trainer.is_world_process_zero():
        (out / "training.json").write_text(json.dumps(info, indent=1) + "\n")
    return info
