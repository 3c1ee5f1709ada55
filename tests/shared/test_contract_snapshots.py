"""A JSON-schema snapshot of every wire model, so a contract change is a reviewed diff.

Every `Contract` subclass defined in a module of `robogpt_shared.contracts` is found automatically.
After an intended change: `ROBOGPT_UPDATE_SNAPSHOTS=1 pytest tests/shared/test_contract_snapshots.py`
and commit the files under tests/shared/snapshots/<module>/.
"""

from __future__ import annotations

import importlib
import inspect
import json
import os
import pkgutil
from pathlib import Path

import pytest

import robogpt_shared.contracts as contracts_pkg
from robogpt_shared.contracts.base import Contract

SNAPSHOTS = Path(__file__).parent / "snapshots"
UPDATE = os.environ.get("ROBOGPT_UPDATE_SNAPSHOTS") == "1"


def _models() -> list[tuple[str, type[Contract]]]:
    found = []
    for info in pkgutil.iter_modules(contracts_pkg.__path__):
        module = importlib.import_module(f"{contracts_pkg.__name__}.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, Contract) and obj is not Contract and obj.__module__ == module.__name__:
                found.append((info.name, obj))
    return sorted(found, key=lambda m: (m[0], m[1].__name__))


MODELS = _models()


def test_contracts_exist():
    assert len(MODELS) >= 5


@pytest.mark.parametrize(("module", "model"), MODELS, ids=[f"{m}.{c.__name__}" for m, c in MODELS])
def test_schema_matches_snapshot(module: str, model: type[Contract]):
    schema = model.model_json_schema(mode="validation")
    path = SNAPSHOTS / module / f"{model.__name__}.json"
    text = json.dumps(schema, indent=2, sort_keys=True) + "\n"
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    assert path.exists(), f"no snapshot for {module}.{model.__name__}: run with ROBOGPT_UPDATE_SNAPSHOTS=1"
    assert json.loads(path.read_text()) == schema, f"{module}.{model.__name__} changed: review, then update"


@pytest.mark.parametrize(("module", "model"), MODELS, ids=[f"{m}.{c.__name__}" for m, c in MODELS])
def test_unknown_fields_are_rejected(module: str, model: type[Contract]):
    assert model.model_config.get("extra") == "forbid"


def test_no_orphan_snapshots():
    names = {f"{m}/{c.__name__}.json" for m, c in MODELS}
    on_disk = {str(p.relative_to(SNAPSHOTS)) for p in SNAPSHOTS.rglob("*.json")}
    assert on_disk <= names, f"snapshots without a model: {sorted(on_disk - names)}"
