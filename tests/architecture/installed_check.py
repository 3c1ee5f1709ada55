"""Run by test_wheels.py inside the scratch install (`python -S`, wheels on PYTHONPATH): every
service's app starts, becomes ready, and finds its data; the robogpt command answers.

Prints one JSON line: {service: "ok" | the failure}, and where robogpt_shared was imported from.
"""

from __future__ import annotations

import json
import sys
import time

SERVICES = ("simulator", "planner", "perception", "replan", "orchestrator")


def ready(service: str) -> str:
    import importlib

    from fastapi.testclient import TestClient

    app = importlib.import_module(f"robogpt_{service}.main").create_app()
    with TestClient(app) as client:
        deadline = time.monotonic() + 240
        while True:
            r = client.get("/readyz")
            if r.status_code == 200:
                return "ok"
            if time.monotonic() > deadline:
                return f"not ready: {r.text[:300]}"
            time.sleep(0.5)


def main() -> None:
    import robogpt_shared

    out: dict[str, str] = {"robogpt_shared": robogpt_shared.__file__}
    for service in SERVICES:
        try:
            out[service] = ready(service)
        except Exception as exc:  # noqa: BLE001 - reported, the test fails on it
            out[service] = f"{type(exc).__name__}: {exc}"[:500]
    from typer.testing import CliRunner

    from robogpt_cli.main import app

    result = CliRunner().invoke(app, ["--help"])
    out["cli"] = "ok" if result.exit_code == 0 else result.output[-300:]
    print(json.dumps(out))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
