"""A small OpenAI-compatible chat-completions server on loopback, for tests and the bench.

`mode` picks its behaviour: "good" answers like a cautious model (the listed object whose name
shares a word with the target, else null), "garbage" answers prose, "stranger" names an object that
was not listed, "error" answers HTTP 500, "off_protocol" answers JSON without `choices`, "slow"
sleeps `delay_s` first. Every request body is kept in `requests`.
"""

from __future__ import annotations

import json
import re
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Self


def _choose(user: str) -> str | None:
    target = re.search(r"Object not found: (.*)", user).group(1)
    present = re.search(r"Objects present: (.*)", user).group(1).split(", ")
    words = set(re.findall(r"[a-z]+", re.sub(r"(?<=[a-z])(?=[A-Z])", " ", target).lower()))
    for name in present:
        if words & set(re.findall(r"[a-z]+", re.sub(r"(?<=[a-z])(?=[A-Z])", " ", name).lower())):
            return name
    return None


class FakeOpenAI:
    def __init__(self) -> None:
        self.mode = "good"
        self.delay_s = 0.0
        self.requests: list[dict[str, Any]] = []
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: object) -> None:
                pass

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers.get("Content-Length", 0))))
                fake.requests.append({"path": self.path, "body": body, "auth": self.headers.get("Authorization")})
                if fake.mode == "slow" or fake.delay_s:
                    time.sleep(fake.delay_s)
                if self.path != "/v1/chat/completions":
                    return self._send(404, {"error": {"message": "not found"}})
                if fake.mode == "error":
                    return self._send(500, {"error": {"message": "boom"}})
                if fake.mode == "off_protocol":
                    return self._send(200, {"answer": "Sofa"})
                user = body["messages"][-1]["content"]
                content = {
                    "good": json.dumps({"replacement": _choose(user)}),
                    "garbage": "I think you should look for the sofa instead.",
                    "stranger": '```json\n{"replacement": "Bathtub"}\n```',
                }.get(fake.mode, json.dumps({"replacement": _choose(user)}))
                self._send(200, {"id": "fake-1", "object": "chat.completion", "model": body["model"],
                                 "choices": [{"index": 0, "finish_reason": "stop",
                                              "message": {"role": "assistant", "content": content}}]})

            def _send(self, status: int, payload: dict[str, Any]) -> None:
                data = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self._server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self._server.server_address[1]}/v1"

    def __enter__(self) -> Self:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.shutdown()
        self._server.server_close()
