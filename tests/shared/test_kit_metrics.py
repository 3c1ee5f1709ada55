"""/metrics serves the process, platform and GC collectors on the app's own registry, beside the
HTTP metrics and a service's own collectors."""

from __future__ import annotations

from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.settings import ServiceSettings

PROCESS = {"process_cpu_seconds", "process_resident_memory_bytes", "process_virtual_memory_bytes",
           "process_start_time_seconds", "process_open_fds", "process_max_fds"}
PLATFORM = {"python_info"}
GC = {"python_gc_objects_collected", "python_gc_objects_uncollectable", "python_gc_collections"}


def families(text: str) -> dict[str, object]:
    return {f.name: f for f in text_string_to_metric_families(text)}


def test_metrics_has_process_platform_and_gc_collectors():
    app = create_service_app(name="test", version="0", settings=ServiceSettings())
    with TestClient(app) as client:
        client.get("/livez")
        found = families(client.get("/metrics").text)
    assert PROCESS | PLATFORM | GC <= set(found), sorted(found)
    assert "http_requests" in found  # the kit's own metrics are still there
    (info,) = found["python_info"].samples
    assert {"implementation", "major", "minor"} <= set(info.labels)
    (rss,) = found["process_resident_memory_bytes"].samples
    assert rss.value > 0


def test_each_app_has_its_own_registry():
    """Two apps in one process (the in-process stack, the tests) register the collectors twice
    without a clash, each on its own registry."""
    one = create_service_app(name="a", version="0", settings=ServiceSettings())
    two = create_service_app(name="b", version="0", settings=ServiceSettings())
    assert one.state.metrics_registry is not two.state.metrics_registry
    for app in (one, two):
        assert "python_info" in families(TestClient(app).get("/metrics").text)


def test_a_service_keeps_its_own_collectors_beside_them():
    from robogpt_planner.main import create_app
    from robogpt_planner.settings import PlannerSettings

    text = TestClient(create_app(PlannerSettings(default_backend="template"))).get("/metrics").text  # not started
    found = families(text)
    assert PROCESS | PLATFORM | GC <= set(found)
    assert "planner_plans" in found
