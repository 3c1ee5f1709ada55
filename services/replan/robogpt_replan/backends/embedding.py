"""The default strategy: the best candidate by sentence-embedding similarity, above a threshold.

similarity(target, candidate) = the highest cosine between a phrase naming the target and a
phrase naming the candidate (see robogpt_replan.lexicon for the phrases, docs/replan.md for the
figures behind this choice). When both phrases are compounds, the pair counts at most as much as
their head words agree: "wine glass" and "wine bottle" share a modifier (0.83) but name a glass and
a bottle (cosine of the heads 0.5), "nude painting" and "nude sculpture" a painting and a
sculpture. Every ontology phrase is embedded once, at start-up; a request whose target is an
ontology type, or free text seen before, costs no model call.
"""

from __future__ import annotations

from difflib import SequenceMatcher

import numpy as np

from robogpt_shared.contracts.replan import ModelNotReady, ReplanStrategy
from robogpt_replan.backends.base import Decision, Query
from robogpt_replan.embedder import SentenceEmbedder
from robogpt_replan.lexicon import TypeEntry, head_word, is_compound, load_lexicon, normalize_text
from robogpt_replan.settings import ReplanSettings


def cosines(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-by-row dot products of unit vectors, `a @ b.T`, in numpy's own loop rather than BLAS:
    the matrices are small (at most a few dozen by a few hundred rows), and OpenBLAS splits a
    product past ~10^5 multiply-adds over two threads, which on a busy 2-core machine made a
    request that ranks a type with many names (CellPhone, 19) wait ~100 ms for a core (0.1 ms here)."""
    return np.einsum("ik,jk->ij", a, b)


SPELLING = 0.8  # 'toliet' / 'toilet' is 0.83; 'pen' / 'pan' 0.67, 'cup' / 'cd' 0.4
HEAD = 0.8  # a compound whose head word is a one-word name of the candidate: "mixer tap" is a tap


class EmbeddingMatcher:
    name = ReplanStrategy.EMBEDDING

    def __init__(self, embedder: SentenceEmbedder, lexicon: dict[str, TypeEntry] | None = None) -> None:
        self.embedder = embedder
        self.lexicon = lexicon if lexicon is not None else load_lexicon()
        self._ready = False
        self._views = np.zeros((0, 0), dtype=np.float32)
        self._heads = np.zeros((0, 0), dtype=np.float32)  # row i: the head word of phrase i
        self._compound = np.zeros(0, dtype=bool)
        self._type_rows: dict[str, np.ndarray] = {}
        self._text_rows: dict[str, np.ndarray] = {}
        self._name_rows: dict[str, np.ndarray] = {}
        self._gloss = np.zeros((0, 0), dtype=np.float32)
        self._gloss_row: dict[str, int] = {}
        self._one_word = {n: frozenset(p for p in e.names if not is_compound(p)) for n, e in self.lexicon.items()}
        self._all_names = frozenset(p for e in self.lexicon.values() for p in e.names)
        self._one_word_names = frozenset(p for names in self._one_word.values() for p in names)

    @property
    def ready(self) -> bool:
        return self._ready

    def warm(self) -> None:
        """Load the model and embed every phrase of every ontology type (blocking, seconds)."""
        if not self.embedder.loaded:
            self.embedder.load()
        phrases = list(dict.fromkeys(p for e in self.lexicon.values() for p in e.text_views))
        index = {p: i for i, p in enumerate(phrases)}
        self._views = self.embedder.pin(phrases)
        heads = [head_word(p) for p in phrases]
        unique = {h: i for i, h in enumerate(dict.fromkeys(heads))}
        rows = self.embedder.pin(list(unique))
        self._heads = rows[[unique[h] for h in heads]] if phrases else rows
        self._compound = np.array([is_compound(p) for p in phrases], dtype=bool)
        self._type_rows = {n: np.array([index[p] for p in e.type_views]) for n, e in self.lexicon.items()}
        self._text_rows = {n: np.array([index[p] for p in e.text_views]) for n, e in self.lexicon.items()}
        self._name_rows = {n: np.array([index[p] for p in e.names]) for n, e in self.lexicon.items()}
        names = list(self.lexicon)
        self._gloss = self.embedder.pin([f"{e.names[0]}: {e.gloss}" for e in self.lexicon.values()])
        self._gloss_row = {n: i for i, n in enumerate(names)}
        self._ready = True

    def target_phrase(self, query: Query) -> str | None:
        """The free text to embed for this query, or None when the target is an ontology type."""
        return None if query.target_type else normalize_text(query.target)

    def closed_head(self, phrase: str) -> str | None:
        """The head of a closed compound: one word that starts with a one-word ontology name and ends
        in a word the model knows ("pillowcase": a case, not a pillow; "cupboard": a board), else None."""
        if is_compound(phrase):
            return None
        for n in range(len(phrase) - 3, 2, -1):
            if phrase[:n] in self._one_word_names and self.embedder.is_word(phrase[n:]):
                return phrase[n:]
        return None

    def texts(self, phrase: str) -> list[str]:
        """What is embedded for a free-text target: the phrase and its head word."""
        return [phrase, self.closed_head(phrase) or head_word(phrase)]

    def rank(self, query: Query, target_vecs: np.ndarray | None = None) -> list[tuple[str, float]]:
        """Every candidate with its similarity, best first (`target_vecs`: `texts(phrase)`, embedded)."""
        if not self._ready:
            raise ModelNotReady("the embedding model is still loading")
        if not query.candidates:
            return []
        phrase = self.target_phrase(query)
        if phrase is None:  # a type: its names and kind against each candidate's names and kind
            mine = self._type_rows[query.target_type]
            a, a_head, a_compound = self._views[mine], self._heads[mine], self._compound[mine]
            views = self._type_rows
        else:  # free text: as written, against each candidate's names, kind and is_a
            vecs = target_vecs if target_vecs is not None else self.embedder.encode(self.texts(phrase))
            a, a_head, a_compound = vecs[:1], vecs[1:2], np.array([is_compound(phrase)])
            views = self._text_rows
        cands = query.candidates
        rows = [views[c] for c in cands]
        offsets = np.cumsum([0] + [len(r) for r in rows[:-1]])
        theirs = np.concatenate(rows)
        pairs = cosines(a, self._views[theirs])
        both = a_compound[:, None] & self._compound[theirs][None, :]
        if phrase is not None and self.closed_head(phrase):  # a closed compound names its last part
            both = np.ones_like(both)
        if both.any():  # two compounds count at most as much as their heads agree
            pairs = np.where(both, np.minimum(pairs, cosines(a_head, self._heads[theirs])), pairs)
        per_view = pairs.max(axis=0)
        best = np.maximum.reduceat(per_view, offsets)
        gloss = cosines(a, self._gloss[[self._gloss_row[c] for c in cands]]).max(axis=0)
        name_rows = [self._name_rows[c] for c in cands]
        name_offsets = np.cumsum([0] + [len(r) for r in name_rows[:-1]])
        names = np.maximum.reduceat(cosines(a, self._views[np.concatenate(name_rows)]).max(axis=0), name_offsets)
        kind_of = self.kind_of(phrase) if phrase is not None else None
        heads = {kind_of, f"{kind_of}s", kind_of.removesuffix("s")} if kind_of else set()  # "car key": keys
        known = phrase is not None and all(self.embedder.is_word(w) for w in phrase.split())
        scored = []
        for i, c in enumerate(cands):
            s = 1.0 if c == query.target_type else min(1.0, round(float(best[i]), 4))
            if phrase is not None:
                s = max(s, self.spelling(phrase, c, known), HEAD if not self._one_word[c].isdisjoint(heads) else 0.0)
            scored.append((s, float(names[i]), query.pixels.get(c, 0), float(gloss[i]), c))
        # equal scores (two of one kind): the better-observed object first, then the closer name,
        # then the closer description
        scored.sort(key=lambda t: (-t[0], -t[2], -t[1], -t[3], t[4]))
        return [(c, s) for s, _, _, _, c in scored]

    def spelling(self, phrase: str, candidate: str, known: bool) -> float:
        """How closely `phrase` is spelled like one of the candidate's names: the best
        difflib ratio when it is at least SPELLING (a typo: "toliet", "micowave"), else 0. A
        sentence embedding reads a misspelt word as another word; the letters do not. A phrase of
        words the model knows whole (`known`) is no typo: "baseball" is not "basketball" (0.89)."""
        joined = phrase.replace(" ", "").replace("-", "")
        if any(joined == name.replace(" ", "") for name in self.lexicon[candidate].names):
            return 1.0  # spaced apart or run together: "night stand", "trashcan"
        if known:
            return 0.0
        best = max(SequenceMatcher(None, phrase, name).ratio() for name in self.lexicon[candidate].names)
        return round(best, 4) if best >= SPELLING else 0.0

    def kind_of(self, phrase: str) -> str | None:
        """The head word of `phrase` when it is a compound naming a kind of that head: no other
        words of it name a type ("mixer tap": a tap; not "toilet bowl" or "pepper pot", whose first
        word names the toilet and the pepper shaker), else None. A candidate one of whose one-word
        names it is scores at least HEAD: an embedding of the whole phrase weighs the modifier as much
        as the head."""
        words = phrase.split()
        if len(words) < 2:
            return None
        head = head_word(phrase)
        bare = [w.removesuffix("'s") for w in words]  # head_word drops a possessive: "kitchen tap's"
        rest = words[:len(bare) - 1 - bare[::-1].index(head)]
        spans = (" ".join(rest[i:j]) for i in range(len(rest)) for j in range(i + 1, len(rest) + 1))
        return None if not rest or any(x in self._all_names for x in spans) else head

    async def ranked(self, query: Query) -> list[tuple[str, float]]:
        """`rank`, with the model (unseen free text) run off the event loop."""
        phrase = self.target_phrase(query)
        if phrase is not None and query.candidates and self._ready:
            return self.rank(query, await self.embedder.aencode(self.texts(phrase)))
        return self.rank(query)

    async def decide(self, query: Query) -> Decision:
        ranked = await self.ranked(query)
        if not ranked:
            return Decision(replacement=None, similarity=0.0, ranked=[])
        best, score = ranked[0]
        return Decision(replacement=best if score >= query.threshold else None, similarity=score, ranked=ranked)


def create(settings: ReplanSettings, *, matcher: EmbeddingMatcher | None = None) -> EmbeddingMatcher:
    """The registry's factory (backends.STRATEGIES): the matcher over the settings' model."""
    if matcher is not None:
        return matcher
    return EmbeddingMatcher(SentenceEmbedder(settings.model_path, threads=settings.torch_threads,
                                             cache_size=settings.text_cache_size))
