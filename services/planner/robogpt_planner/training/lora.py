"""LoRA fine-tuning of an HF causal LM on the planning dataset (the `hf` backend's text format).

Each example becomes `text_prompt(request) + text_target(plan)` (robogpt_planner.prompt); the loss
is cross-entropy on the target tokens only. The adapter is saved with peft's `save_pretrained`
(adapter_config.json + adapter_model.safetensors), so the `hf` backend loads it with
PLANNER_HF_MODEL_PATH=<base> PLANNER_HF_ADAPTER_PATH=<out>.
"""

from __future__ import annotations

import json
import random
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import PlanRequest


@dataclass(frozen=True)
class LoraConfig:
    seed: int = 0
    epochs: int = 1
    lr: float = 2e-4
    rank: int = 8
    alpha: int = 16
    dropout: float = 0.05
    batch_size: int = 4
    max_tokens: int = 384
    max_steps: int | None = None
    threads: int = 1
    target_modules: tuple[str, ...] | None = None  # None: peft's default for the architecture


def lora_texts(row: dict) -> tuple[str, str]:
    """(prompt, target) of one dataset row in the hf backend's format."""
    from robogpt_planner.prompt import text_prompt, text_target

    request = PlanRequest(instruction=row["instruction"], steps=row["steps"] or None)
    plan = [PlanStep.parse(s) for s in row["plan"]]
    return text_prompt(request), text_target(plan)


def train_lora(dataset: str | Path, base_model: str | Path, out_dir: str | Path, cfg: LoraConfig = LoraConfig(),
               progress: Callable[[int, int, float], None] | None = None) -> dict:
    import torch
    from peft import LoraConfig as PeftLoraConfig
    from peft import get_peft_model
    from transformers import AutoModelForCausalLM, AutoTokenizer

    torch.set_num_threads(cfg.threads)
    random.seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    tok = AutoTokenizer.from_pretrained(str(base_model), local_files_only=True)
    lm = AutoModelForCausalLM.from_pretrained(str(base_model), local_files_only=True, dtype=torch.float32)
    peft_cfg = PeftLoraConfig(r=cfg.rank, lora_alpha=cfg.alpha, lora_dropout=cfg.dropout, task_type="CAUSAL_LM",
                              target_modules=list(cfg.target_modules) if cfg.target_modules else None)
    model = get_peft_model(lm, peft_cfg)
    rows = [json.loads(line) for line in Path(dataset).read_text(encoding="utf-8").splitlines() if line.strip()]
    pairs = [lora_texts(r) for r in rows]
    eos = tok.eos_token or tok.sep_token or ""
    pad_id = tok.pad_token_id if tok.pad_token_id is not None else (tok.eos_token_id or 0)
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=cfg.lr)
    per_epoch = -(-len(pairs) // cfg.batch_size)
    total = per_epoch * cfg.epochs if cfg.max_steps is None else min(cfg.max_steps, per_epoch * cfg.epochs)
    step, loss_value = 0, float("nan")
    model.train()
    while step < total:
        order = list(range(len(pairs)))
        random.Random(cfg.seed + step // per_epoch).shuffle(order)
        for start in range(0, len(order), cfg.batch_size):
            ids, labels = [], []
            for i in order[start : start + cfg.batch_size]:
                prompt, target = pairs[i]
                p = tok(prompt, add_special_tokens=False)["input_ids"]
                t = tok(target + eos, add_special_tokens=False)["input_ids"]
                seq = (p + t)[: cfg.max_tokens]
                ids.append(seq)
                labels.append(([-100] * len(p) + t)[: cfg.max_tokens])
            width = max(len(s) for s in ids)
            input_ids = torch.tensor([s + [pad_id] * (width - len(s)) for s in ids])
            mask = torch.tensor([[1] * len(s) + [0] * (width - len(s)) for s in ids])
            target = torch.tensor([lab + [-100] * (width - len(lab)) for lab in labels])
            loss = model(input_ids=input_ids, attention_mask=mask, labels=target).loss
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            loss_value = loss.item()
            if progress is not None:
                progress(step, total, loss_value)
            if step >= total:
                break
    out = Path(out_dir)
    model.save_pretrained(str(out))
    info = {"base_model": str(base_model), "steps": step, "final_loss": loss_value, "examples": len(pairs),
            "trainable_parameters": sum(p.numel() for p in params)}
    (out / "training.json").write_text(json.dumps(info, indent=1) + "\n")
    return info
