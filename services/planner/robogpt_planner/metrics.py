"""The planner's own Prometheus collectors, served beside the kit's HTTP metrics on /metrics."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Histogram


class PlannerMetrics:
    def __init__(self, registry: CollectorRegistry | None = None) -> None:
        self.registry = registry or CollectorRegistry()
        self.plans = Counter("planner_plans_total", "Instructions planned, by backend and outcome (ok or an error code)",
                             ["backend", "outcome"], registry=self.registry)
        self.seconds = Histogram("planner_backend_seconds", "Backend time per instruction", ["backend"],
                                 registry=self.registry,
                                 buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 10, 30))

    def observe(self, backend: str, outcome: str, seconds: float | None = None, n: int = 1) -> None:
        self.plans.labels(backend, outcome).inc(n)
        if seconds is not None:
            for _ in range(n):
                self.seconds.labels(backend).observe(seconds)

    def collect(self):
        return self.registry.collect()
