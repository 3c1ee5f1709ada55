"""Re-Plan's fake OpenAI-compatible model (a real server on loopback, see tests/support).

`mode` picks its behaviour: "good" answers like a cautious model (the listed object whose name
shares a word with the target, else null), "garbage" answers prose, "stranger" names an object that
was not listed, "error" answers HTTP 500, "off_protocol" answers JSON without `choices`, "slow"
sleeps `delay_s` first.
"""

from __future__ import annotations

import json
import re
import time
from typing import Any

from tests.support.fake_openai import FakeOpenAIServer, completion


def _words(name: str) -> set[str]:
    return set(re.findall(r"[a-z]+", re.sub(r"(?<=[a-z])(?=[A-Z])", " ", name).lower()))


def _choose(user: str) -> str | None:
    target = re.search(r"Object not found: (.*)", user).group(1)
    present = re.search(r"Objects present: (.*)", user).group(1).split(", ")
    return next((name for name in present if _words(target) & _words(name)), None)


class FakeOpenAI(FakeOpenAIServer):
    def __init__(self) -> None:
        super().__init__()
        self.mode = "good"
        self.delay_s = 0.0

    def respond(self, body: dict[str, Any]) -> tuple[int, dict[str, Any] | str]:
        if self.mode == "slow" or self.delay_s:
            time.sleep(self.delay_s)
        if self.mode == "error":
            return 500, {"error": {"message": "boom"}}
        if self.mode == "off_protocol":
            return 200, {"answer": "Sofa"}
        user = body["messages"][-1]["content"]
        content = {
            "garbage": "I think you should look for the sofa instead.",
            "stranger": '```json\n{"replacement": "Bathtub"}\n```',
        }.get(self.mode, json.dumps({"replacement": _choose(user)}))
        return 200, completion(body["model"], content)
