"""The planner's fake OpenAI-compatible model (a real server on loopback, see tests/support).

It answers the subgoals of the canonical plan it was given for an instruction (`answers`), so a
test knows what a correct backend must return. `mode` switches it to the failures a real server
shows: garbage text, a body that is not a completion, HTTP 500, or rejecting `response_format`
(a server without JSON-schema support).
"""

from __future__ import annotations

import json
from typing import Any

from tests.support.fake_openai import FakeOpenAIServer, completion


class FakeOpenAI(FakeOpenAIServer):
    def __init__(self) -> None:
        super().__init__()
        self.answers: dict[str, list[str]] = {}
        self.mode = "ok"

    def respond(self, body: dict[str, Any]) -> tuple[int, dict[str, Any] | str]:
        if self.mode == "http500":
            return 500, "upstream exploded"
        if self.mode == "no_schema" and "response_format" in body:
            return 400, {"error": {"message": "response_format is not supported"}}
        if self.mode == "not_completion":
            return 200, {"hello": "world"}
        user = body["messages"][-1]["content"]
        instruction = user.split("### Instruction:\n", 1)[1].split("\n", 1)[0]
        answer = self.answers.get(instruction, ["find a banana"])
        if self.mode == "garbage":
            content = "I am a teapot. ¯\\_(ツ)_/¯"
        elif "response_format" in body:
            content = json.dumps({"subgoals": answer})
        else:  # without a schema, a numbered list as chat models write it
            content = "Sure! Here is the plan:\n" + "\n".join(f"{i + 1}. {s}" for i, s in enumerate(answer))
        return 200, completion(body.get("model"), content)
