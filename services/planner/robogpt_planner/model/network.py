"""The planner network: a small transformer decoder over frozen MiniLM token states.

It writes the program one goal at a time. Each decoder position reads the embedding of the goal
before it (or a start vector), attends to the instruction's token states, and predicts every slot
of its goal at once: the task type (or END), object, sliced, receptacle, movable receptacle, lamp,
count, container, heat source, vessel, basin. The two open slots (object, receptacle) are scored
against a type table built from MiniLM embeddings of the type names, so the scores of rarely seen
types start from what their names mean.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from robogpt_planner.model.encoder import HIDDEN
from robogpt_planner.model.program import IGNORE, MAX_GOALS, SLOTS, slot_sizes, vocab
from torch import Tensor, nn

TYPE_SLOTS = ("object", "parent")
NEG = -1e4


class DecoderLayer(nn.Module):
    """Pre-norm: causal self-attention over the goals so far, cross-attention to the instruction,
    feed-forward. The instruction's keys and values are computed once (`PlannerNet.memory`) and
    shared by every layer, so the cost per input token is one projection, not one per layer."""

    def __init__(self, d: int, heads: int, d_ff: int, dropout: float, d_kv: int) -> None:
        super().__init__()
        self.heads = heads
        self.d_kv = d_kv
        self.self_attn = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.q = nn.Linear(d, d_kv)
        self.o = nn.Linear(d_kv, d)
        self.ff = nn.Sequential(nn.Linear(d, d_ff), nn.GELU(), nn.Dropout(dropout), nn.Linear(d_ff, d))
        self.n1, self.n2, self.n3 = nn.LayerNorm(d), nn.LayerNorm(d), nn.LayerNorm(d)
        self.drop = nn.Dropout(dropout)

    def forward(self, x: Tensor, keys: Tensor, values: Tensor, key_pad: Tensor, causal: Tensor) -> Tensor:
        h = self.n1(x)
        x = x + self.drop(self.self_attn(h, h, h, attn_mask=causal, need_weights=False)[0])
        b, t, _ = x.shape
        q = self.q(self.n2(x)).view(b, t, self.heads, self.d_kv // self.heads).transpose(1, 2)
        mask = ~key_pad[:, None, None, :]
        a = nn.functional.scaled_dot_product_attention(q, keys, values, attn_mask=mask)
        x = x + self.drop(self.o(a.transpose(1, 2).reshape(b, t, self.d_kv)))
        return x + self.drop(self.ff(self.n3(x)))


@dataclass(frozen=True)
class NetConfig:
    d_model: int = 256
    n_heads: int = 8
    n_layers: int = 4
    d_ff: int = 768
    dropout: float = 0.1
    d_kv: int = 256  # width of the instruction's keys/values: the cost per input token

    def as_dict(self) -> dict:
        return asdict(self)


class PlannerNet(nn.Module):
    def __init__(self, cfg: NetConfig, type_names: Tensor) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        sizes = slot_sizes()
        n_types = len(vocab().types)
        if tuple(type_names.shape) != (n_types, HIDDEN):
            raise ValueError(f"type name embeddings must be {n_types}x{HIDDEN}")
        self.register_buffer("type_names", type_names.float().clone())
        v = vocab()
        self.register_buffer("static_mask", torch.stack([
            torch.tensor(v.object_ok), torch.tensor(v.parent_ok)]).float())
        self.mem_kv = nn.Linear(HIDDEN, 2 * cfg.d_kv)
        self.type_proj = nn.Linear(HIDDEN, d)
        self.type_delta = nn.Embedding(n_types, d)
        nn.init.zeros_(self.type_delta.weight)
        self.pos = nn.Embedding(MAX_GOALS + 1, d)
        self.bos = nn.Parameter(torch.zeros(d))
        self.slot_emb = nn.ModuleDict({s: nn.Embedding(sizes[s], d) for s in SLOTS if s not in TYPE_SLOTS})
        self.type_slot_emb = nn.Embedding(len(TYPE_SLOTS), d)
        self.layers = nn.ModuleList(DecoderLayer(d, cfg.n_heads, cfg.d_ff, cfg.dropout, cfg.d_kv) for _ in range(cfg.n_layers))
        self.norm = nn.LayerNorm(d)
        self.heads = nn.ModuleDict({s: nn.Linear(d, d if s in TYPE_SLOTS else sizes[s]) for s in SLOTS})
        self.type_bias = nn.Parameter(torch.zeros(len(TYPE_SLOTS), n_types))
        # a plain classifier beside the name-similarity score: it learns fast what the names cannot say
        self.type_linear = nn.ModuleDict({s: nn.Linear(d, n_types) for s in TYPE_SLOTS})

    def type_table(self) -> Tensor:
        return self.type_proj(self.type_names) + self.type_delta.weight

    def memory(self, states: Tensor) -> tuple[Tensor, Tensor]:
        """Keys and values [B, heads, L, d/heads] of the instruction's token states [B, L, 384]."""
        b, n, _ = states.shape
        # MiniLM's last layer already ends in a LayerNorm
        kv = self.mem_kv(states).view(b, n, 2, self.cfg.n_heads, -1)
        return kv[:, :, 0].transpose(1, 2), kv[:, :, 1].transpose(1, 2)

    def embed_prev(self, prev: Tensor, table: Tensor) -> Tensor:
        """Input vectors [B, T, d] from the previous goals' labels [B, T, S] (row 0 = start)."""
        b, t, _ = prev.shape
        x = self.pos.weight[:t].unsqueeze(0).expand(b, t, -1).clone()
        x[:, 0] = x[:, 0] + self.bos
        for i, s in enumerate(SLOTS):
            lab = prev[:, 1:, i]
            ok = lab != IGNORE
            safe = lab.clamp(min=0)
            if s in TYPE_SLOTS:
                e = table[safe] + self.type_slot_emb.weight[TYPE_SLOTS.index(s)]
            else:
                e = self.slot_emb[s](safe)
            x[:, 1:] = x[:, 1:] + e * ok.unsqueeze(-1)
        return x

    def forward(self, memory: tuple[Tensor, Tensor], mem_pad: Tensor, prev: Tensor,
                table: Tensor | None = None) -> dict[str, Tensor]:
        """Slot logits {slot: [B, T, size]}; `mem_pad` is True at padding; `prev` as in embed_prev;
        `table` is `type_table()`, passed in by a caller that decodes many positions."""
        table = self.type_table() if table is None else table
        x = self.embed_prev(prev, table)
        t = x.shape[1]
        causal = torch.triu(torch.ones(t, t, dtype=torch.bool, device=x.device), diagonal=1)
        keys, values = memory
        for layer in self.layers:
            x = layer(x, keys, values, mem_pad, causal)
        h = self.norm(x)
        out = {}
        for s in SLOTS:
            y = self.heads[s](h)
            if s in TYPE_SLOTS:
                k = TYPE_SLOTS.index(s)
                y = y @ table.t() / table.shape[1] ** 0.5 + self.type_bias[k] + self.type_linear[s](h)
                y = y.masked_fill(self.static_mask[k] == 0, NEG)
            out[s] = y
        return out
