"""The slot reader: the top MiniLM layers, fine-tuned, with one classifier per ALFRED slot.

FILM / Prompter read an ALFRED instruction with fine-tuned BERT classifiers (task type, object,
receptacle, ...). The reader does that with MiniLM: it takes the frozen encoder's hidden states
after layer `6 - n_layers` (the same forward pass the decoder's states come from), runs its own
copy of the last `n_layers` layers (initialised from MiniLM, then fine-tuned), pools the tokens once
per slot (a learned query per slot, beside [CLS]) and scores every value of the first goal's
ALFRED slots: task type, object, sliced, receptacle, movable receptacle, lamp.

At inference its log-probabilities are fused with the decoder's at the first goal position
(`constrained_decode.decode(..., prior=..., alpha=...)`): the product of the two, renormalised. The
decoder keeps the program (END, later goals, count, container, ...), so the multi-goal categories
still decode; the reader sharpens the first goal, which is all of an ALFRED task.

The blocks are plain torch (post-norm BERT), loaded from MiniLM's weights, so the reader does not
depend on transformers' internals.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
from robogpt_planner.model.encoder import HIDDEN
from robogpt_planner.model.program import TASKS, slot_sizes, vocab
from torch import Tensor, nn

READER_SLOTS = ("task", "object", "sliced", "parent", "mrecep", "toggle")
N_MINILM_LAYERS = 6
HEADS = 12
D_FF = 1536
EPS = 1e-12
NEG = -1e4


class BertBlock(nn.Module):
    """One BERT layer (post-norm), parameter names as MiniLM's `encoder.layer.N.*` after `rename`."""

    def __init__(self, dropout: float = 0.1) -> None:
        super().__init__()
        self.q, self.k, self.v = nn.Linear(HIDDEN, HIDDEN), nn.Linear(HIDDEN, HIDDEN), nn.Linear(HIDDEN, HIDDEN)
        self.attn_out = nn.Linear(HIDDEN, HIDDEN)
        self.ln1 = nn.LayerNorm(HIDDEN, eps=EPS)
        self.ff1, self.ff2 = nn.Linear(HIDDEN, D_FF), nn.Linear(D_FF, HIDDEN)
        self.ln2 = nn.LayerNorm(HIDDEN, eps=EPS)
        self.drop = nn.Dropout(dropout)
        self.p = dropout

    def forward(self, x: Tensor, pad: Tensor) -> Tensor:
        b, n, _ = x.shape

        def split(t: Tensor) -> Tensor:
            return t.view(b, n, HEADS, HIDDEN // HEADS).transpose(1, 2)

        mask = ~pad[:, None, None, :]
        a = nn.functional.scaled_dot_product_attention(
            split(self.q(x)), split(self.k(x)), split(self.v(x)), attn_mask=mask,
            dropout_p=self.p if self.training else 0.0)
        x = self.ln1(x + self.drop(self.attn_out(a.transpose(1, 2).reshape(b, n, HIDDEN))))
        h = self.ff2(nn.functional.gelu(self.ff1(x)))
        return self.ln2(x + self.drop(h))


_RENAME = {
    "attention.self.query": "q", "attention.self.key": "k", "attention.self.value": "v",
    "attention.output.dense": "attn_out", "attention.output.LayerNorm": "ln1",
    "intermediate.dense": "ff1", "output.dense": "ff2", "output.LayerNorm": "ln2",
}


def block_state(minilm_state: dict[str, Tensor], layer: int) -> dict[str, Tensor]:
    """MiniLM's layer `layer` as a BertBlock state dict."""
    out = {}
    prefix = f"encoder.layer.{layer}."
    for key, value in minilm_state.items():
        if not key.startswith(prefix):
            continue
        rest = key[len(prefix):]
        for hf, ours in _RENAME.items():
            if rest.startswith(hf + "."):
                out[ours + rest[len(hf):]] = value
                break
    return out


@dataclass(frozen=True)
class ReaderConfig:
    n_layers: int = 6     # fine-tuned top layers; reads the hidden states after layer 6 - n_layers
    dropout: float = 0.1

    @property
    def from_layer(self) -> int:
        return N_MINILM_LAYERS - self.n_layers

    def as_dict(self) -> dict:
        return asdict(self)


class SlotReader(nn.Module):
    def __init__(self, cfg: ReaderConfig) -> None:
        super().__init__()
        if not 1 <= cfg.n_layers <= N_MINILM_LAYERS:
            raise ValueError(f"n_layers must be 1..{N_MINILM_LAYERS}")
        self.cfg = cfg
        sizes = slot_sizes()
        v = vocab()
        self.blocks = nn.ModuleList(BertBlock(cfg.dropout) for _ in range(cfg.n_layers))
        self.queries = nn.Parameter(torch.randn(len(READER_SLOTS), HIDDEN) * 0.02)
        self.drop = nn.Dropout(cfg.dropout)
        self.heads = nn.ModuleDict({s: nn.Linear(2 * HIDDEN, sizes[s]) for s in READER_SLOTS})
        task_ok = torch.ones(sizes["task"])
        task_ok[TASKS.index("END")] = 0
        self.register_buffer("masks_task", task_ok)
        self.register_buffer("masks_object", torch.tensor(v.object_ok).float())
        self.register_buffer("masks_parent", torch.tensor(v.parent_ok).float())

    def init_from_minilm(self, minilm_state: dict[str, Tensor]) -> None:
        for i, block in enumerate(self.blocks):
            block.load_state_dict(block_state(minilm_state, self.cfg.from_layer + i))

    def forward(self, hidden: Tensor, pad: Tensor) -> dict[str, Tensor]:
        """Slot logits {slot: [B, size]} from hidden states [B, L, 384] after layer `from_layer`
        (`pad` True at padding)."""
        x = hidden
        for block in self.blocks:
            x = block(x, pad)
        scores = torch.einsum("bld,sd->bsl", x, self.queries) / math.sqrt(HIDDEN)
        scores = scores.masked_fill(pad[:, None, :], NEG)
        pooled = torch.einsum("bsl,bld->bsd", scores.softmax(-1), x)
        cls = x[:, 0]
        out = {}
        for i, s in enumerate(READER_SLOTS):
            y = self.heads[s](self.drop(torch.cat([pooled[:, i], cls], -1)))
            mask = getattr(self, f"masks_{s}", None)
            if mask is not None:
                y = y.masked_fill(mask == 0, NEG)
            out[s] = y
        return out
