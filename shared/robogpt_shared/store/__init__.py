"""The Redis episode store."""

from robogpt_shared.store.episodes import EpisodeConflict, EpisodeNotFound, EpisodeStore, StoreSchemaMismatch

__all__ = ["EpisodeConflict", "EpisodeNotFound", "EpisodeStore", "StoreSchemaMismatch"]
