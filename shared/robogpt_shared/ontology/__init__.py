"""The ALFRED / AI2-THOR ontology, shipped as package data (see data/SOURCES.md; ALFRED is MIT).

`load_ontology()` reads it once per process.
"""

from robogpt_shared.ontology.model import ObjectInfo, Ontology, canonical_type, load_ontology

__all__ = ["ObjectInfo", "Ontology", "canonical_type", "load_ontology"]
