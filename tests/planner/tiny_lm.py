"""A tiny causal LM built here, offline: a byte-level BPE tokenizer trained on the prompts and a
2-layer GPT-2 trained for a few seconds to write the plans of two instructions. Random weights
would only ever test the error path; this one can really plan what it memorised."""

from __future__ import annotations

from pathlib import Path

from robogpt_planner.prompt import text_prompt, text_target
from robogpt_shared.contracts.planner import PlanRequest
from robogpt_shared.plan import Goal, TaskType, expand

MEMORISED = {
    "Put a washed apple in the fridge.": expand(Goal(TaskType.PICK_CLEAN_THEN_PLACE, "Apple", "Fridge")),
    "Look at the book under the desk lamp.": expand(Goal(TaskType.LOOK_AT_OBJ_IN_LIGHT, "Book", toggle="DeskLamp")),
}
EOS = "<eos>"
# an instruct model's template, in miniature: role markers, the end of a turn is the EOS token
CHAT_TEMPLATE = ("{% for m in messages %}<|{{ m['role'] }}|>\n{{ m['content'] }}<eos>\n{% endfor %}"
                 "{% if add_generation_prompt %}<|assistant|>\n{% endif %}")
CHAT_MARKERS = ["<|user|>", "<|assistant|>"]


def build(path: Path, steps: int = 300, arch: str = "gpt2", chat: bool = False) -> Path:
    """`arch`: "gpt2" or "llama" (the architecture of a Llama-7B RoboPlanner fine-tune, 2 tiny layers).
    `chat`: the tokenizer has CHAT_TEMPLATE, and the model learns the plans in the sequences the hf
    backend and LoRA training make with it (backends.hf.prompt_ids + target_ids)."""
    import torch
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
    from transformers import (
        GPT2Config,
        GPT2LMHeadModel,
        LlamaConfig,
        LlamaForCausalLM,
        PreTrainedTokenizerFast,
    )

    torch.manual_seed(0)
    texts = [text_prompt(PlanRequest(instruction=i)) + text_target(p) for i, p in MEMORISED.items()]
    bpe = Tokenizer(models.BPE())
    bpe.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    bpe.decoder = decoders.ByteLevel()
    special = [EOS, "<pad>", *(CHAT_MARKERS if chat else [])]
    bpe.train_from_iterator(texts, trainers.BpeTrainer(vocab_size=400, special_tokens=special,
                                                       initial_alphabet=pre_tokenizers.ByteLevel.alphabet()))
    tokenizer = PreTrainedTokenizerFast(tokenizer_object=bpe, eos_token=EOS, pad_token="<pad>",
                                        chat_template=CHAT_TEMPLATE if chat else None)
    ids = {"eos_token_id": tokenizer.eos_token_id, "bos_token_id": tokenizer.eos_token_id}
    if arch == "llama":
        model = LlamaForCausalLM(LlamaConfig(vocab_size=len(tokenizer), hidden_size=64, intermediate_size=128,
                                             num_hidden_layers=2, num_attention_heads=2, num_key_value_heads=2,
                                             max_position_embeddings=512, **ids))
    else:
        model = GPT2LMHeadModel(GPT2Config(vocab_size=len(tokenizer), n_positions=256, n_embd=64, n_layer=2,
                                           n_head=2, **ids))
    if chat:
        from robogpt_planner.backends.hf import prompt_ids, target_ids

        requests = [(PlanRequest(instruction=i), p) for i, p in MEMORISED.items()]
        batch = [torch.tensor(prompt_ids(tokenizer, r) + target_ids(tokenizer, r, p)) for r, p in requests]
    else:
        batch = [tokenizer(t + EOS, return_tensors="pt")["input_ids"][0] for t in texts]
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    model.train()
    for _ in range(steps):
        for ids in batch:
            loss = model(input_ids=ids[None], labels=ids[None]).loss
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    model.eval()
    model.save_pretrained(path)
    tokenizer.save_pretrained(path)
    return path


def build_lora(base: Path, path: Path) -> Path:
    """A LoRA adapter over the tiny model, freshly initialised (B = 0: the base model's outputs)."""
    from peft import LoraConfig, get_peft_model
    from transformers import AutoModelForCausalLM

    model = AutoModelForCausalLM.from_pretrained(base, local_files_only=True)
    peft_model = get_peft_model(model, LoraConfig(r=4, lora_alpha=8, target_modules=["c_attn"], fan_in_fan_out=True))
    peft_model.save_pretrained(path)
    return path
