"""The kit's JSON log lines: one object per line, fields beside the message, never over it."""

from __future__ import annotations

import json
import logging

from robogpt_shared.kit.logging import JsonFormatter


def _line(msg: str, fields: dict) -> dict:
    record = logging.LogRecord("robogpt.worker", logging.INFO, __file__, 1, msg, None, None)
    record.fields = fields
    return json.loads(JsonFormatter("worker").format(record))


def test_fields_sit_beside_the_message():
    line = _line("reclaimed", {"entry": "1-0", "consumer": "w-1"})
    assert line["msg"] == "reclaimed" and line["entry"] == "1-0" and line["consumer"] == "w-1"
    assert line["service"] == "worker" and line["logger"] == "robogpt.worker"


def test_a_field_named_like_a_key_of_the_line_does_not_hide_it():
    line = _line("reclaimed", {"msg": "1-0", "level": "x"})
    assert line["msg"] == "reclaimed" and line["level"] == "INFO"
    assert line["field_msg"] == "1-0" and line["field_level"] == "x"
