"""The MiniLM state cache of training: the frozen encoder's token states of every distinct input,
computed once and kept on disk, so the epochs read them instead of running MiniLM again."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robogpt_planner.model.encoder import HIDDEN, TextEncoder


def input_key(goal: str, steps: Sequence[str] | None) -> str:
    """The cache key of one input: goal and steps exactly as the encoder sees them."""
    joined = " ".join(s.strip() for s in steps) if steps else ""
    return hashlib.sha1(f"{goal.strip()}\x1f{joined}".encode()).hexdigest()


class StateCache:
    """Encoder states on disk: `states.f16` (all tokens, float16, concatenated) + `index.json`
    (key → [offset, length]). Appending only encodes inputs not yet cached."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._index_path = self.folder / "index.json"
        self._data_path = self.folder / "states.f16"
        self.index: dict[str, list[int]] = (
            json.loads(self._index_path.read_text()) if self._index_path.exists() else {}
        )
        self._array: np.ndarray | None = None

    def __contains__(self, key: str) -> bool:
        return key in self.index

    def missing(self, items: Sequence[tuple[str, Sequence[str] | None]]) -> list[tuple[str, Sequence[str] | None]]:
        seen: set[str] = set()
        todo = []
        for goal, steps in items:
            k = input_key(goal, steps)
            if k not in self.index and k not in seen:
                seen.add(k)
                todo.append((goal, steps))
        return todo

    def add(self, encoder: TextEncoder, items: Sequence[tuple[str, Sequence[str] | None]],
            batch_size: int = 64, progress=None) -> int:
        """Encode and append every input not cached yet; returns how many were encoded."""
        todo = self.missing(items)
        todo.sort(key=lambda it: len(it[0]) + sum(len(s) for s in (it[1] or ())))
        offset = self._data_path.stat().st_size // 2 if self._data_path.exists() else 0
        with self._data_path.open("ab") as fh:
            for start in range(0, len(todo), batch_size):
                chunk = todo[start : start + batch_size]
                for (goal, steps), states in zip(chunk, encoder.encode(chunk), strict=True):
                    fh.write(states.astype(np.float16).tobytes())
                    self.index[input_key(goal, steps)] = [offset // HIDDEN, len(states)]
                    offset += states.size
                fh.flush()
                self._index_path.write_text(json.dumps(self.index))
                if progress is not None:
                    progress(len(chunk))
        self._array = None
        return len(todo)

    def get(self, key: str) -> np.ndarray:
        if self._array is None:
            self._array = np.memmap(self._data_path, dtype=np.float16, mode="r").reshape(-1, HIDDEN)
        row, n = self.index[key]
        return self._array[row : row + n]
