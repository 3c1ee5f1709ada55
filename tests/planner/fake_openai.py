"""A local fake OpenAI-compatible server (real HTTP on a free port), speaking /v1/chat/completions.

Its "model" answers the subgoals of the canonical plan it was given for an instruction (`answers`),
so a test knows what a correct backend must return. `mode` switches it to the failures a real
server shows: garbage text, a body that is not a completion, HTTP 500, or rejecting
`response_format` (a server without JSON-schema support).
"""

from __future__ import annotations

import json
import socket
import threading
import time
from typing import Any, Self

import uvicorn
from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse, PlainTextResponse


class FakeOpenAI:
    def __init__(self) -> None:
        self.answers: dict[str, list[str]] = {}
        self.mode = "ok"
        self.requests: list[dict[str, Any]] = []
        self.app = FastAPI()
        self.app.post("/v1/chat/completions")(self._complete)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.server = uvicorn.Server(uvicorn.Config(self.app, host="127.0.0.1", port=self.port, log_level="error"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def __enter__(self) -> Self:
        self.thread.start()
        for _ in range(200):
            if self.server.started:
                return self
            time.sleep(0.02)
        raise RuntimeError("fake OpenAI server did not start")

    def __exit__(self, *exc: object) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=5)

    async def _complete(self, request: Request):
        body = await request.json()
        self.requests.append(body)
        if self.mode == "http500":
            return PlainTextResponse("upstream exploded", status_code=500)
        if self.mode == "no_schema" and "response_format" in body:
            return JSONResponse({"error": {"message": "response_format is not supported"}}, status_code=400)
        if self.mode == "not_completion":
            return JSONResponse({"hello": "world"})
        user = body["messages"][-1]["content"]
        instruction = user.split("### Instruction:\n", 1)[1].split("\n", 1)[0]
        if self.mode == "garbage":
            content = "I am a teapot. ¯\\_(ツ)_/¯"
        elif "response_format" in body:
            content = json.dumps({"subgoals": self.answers.get(instruction, ["find a banana"])})
        else:  # without a schema, a numbered list as chat models write it
            answer = self.answers.get(instruction, ["find a banana"])
            content = "Sure! Here is the plan:\n" + "\n".join(f"{i + 1}. {s}" for i, s in enumerate(answer))
        return {
            "id": "chatcmpl-fake",
            "object": "chat.completion",
            "model": body.get("model"),
            "choices": [{"index": 0, "finish_reason": "stop", "message": {"role": "assistant", "content": content}}],
        }
