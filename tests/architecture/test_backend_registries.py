"""One conformance test over every registered backend of every service (as Gymnasium's
tests/envs/test_envs.py runs over its registry): each service plugs in backends one way, the
kit's Registry, and `GET /backends` lists every entry with why one cannot be built here."""

from __future__ import annotations

import pytest

from robogpt_shared.kit.registry import BackendMissing, Registry

from robogpt_perception.backends import PERCEPTION_BACKENDS
from robogpt_planner.registry import BACKENDS as PLANNER_BACKENDS
from robogpt_replan.backends import STRATEGIES
from robogpt_simulator.backends.registry import SIMULATORS

REGISTRIES: dict[str, Registry] = {"planner": PLANNER_BACKENDS, "perception": PERCEPTION_BACKENDS,
                                   "replan": STRATEGIES, "simulator": SIMULATORS}
ENTRIES = [(service, entry) for service, registry in REGISTRIES.items() for entry in registry]


def test_every_service_registers_its_backends_in_the_kit_registry():
    assert {s: r.kind for s, r in REGISTRIES.items()} == {s: s for s in REGISTRIES}
    assert all(len(r.names()) >= 2 for r in REGISTRIES.values())


@pytest.mark.parametrize(("service", "entry"), ENTRIES, ids=[f"{s}:{e.name}" for s, e in ENTRIES])
def test_a_backend_loads_where_installed_and_says_why_where_not(service, entry):
    status = next(s for s in REGISTRIES[service].status() if s.name == entry.name)
    assert entry.target.startswith(f"robogpt_{service}."), "a service registers only its own code"
    if entry.missing():
        assert not status.installed and status.reason == f"not installed: {', '.join(entry.missing())}"
        with pytest.raises(BackendMissing):
            entry.load()
    else:
        assert status.installed and status.reason is None
        assert callable(entry.load())
    assert status.summary, "every backend says what it is"


def _served(service: str) -> list[dict]:
    from fastapi.testclient import TestClient

    module = __import__(f"robogpt_{service}.main", fromlist=["create_app"])
    with TestClient(module.create_app()) as client:
        r = client.get("/backends")
    assert r.status_code == 200, r.text
    return r.json()["backends"]


@pytest.mark.parametrize("service", ["perception", "replan", "simulator"])
def test_get_backends_lists_every_registered_backend(service):
    served = _served(service)
    assert [b["name"] for b in served] == REGISTRIES[service].names()
    assert [b["installed"] for b in served] == [not e.missing() for e in REGISTRIES[service]]


def test_the_planner_lists_its_configured_backends_with_why_one_is_not_ready():
    served = _served("planner")
    assert {b["name"] for b in served} <= set(PLANNER_BACKENDS.names())
    for b in served:
        missing = PLANNER_BACKENDS.entry(b["name"]).missing()
        if missing:
            assert not b["ready"] and "not installed" in b["detail"]
