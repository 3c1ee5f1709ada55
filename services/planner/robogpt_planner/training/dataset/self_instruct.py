"""Self-instruct with template feedback (RoboGPT §3.1): an LLM writes new instruction/plan pairs
from few-shot samples; each pair is classified, checked and repaired, or dropped.

Feedback for one answer:
1. action list: every line must be `<Action> <Type>` with one of the eight actions; a type name is
   mapped to the ontology (case, spaces, the synonyms in `names`), else the pair is dropped;
2. repair: the Open/Close that canonical plans put around an openable receptacle are inserted
   where the model left them out, and repeated Navigate lines are merged;
3. classification: the plan is cut into goals (`classify.parse_goals`); a plan that is no
   concatenation of goal expansions is dropped;
4. task requirements: every goal's object and receptacle must be named in the instruction;
5. the symbolic validator (preconditions and effects) must pass, and each goal must be achieved.
"""

from __future__ import annotations

import json
import random
import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import httpx
from robogpt_shared.contracts.plan import Action, PlanStep
from robogpt_shared.ontology import canonical_type
from robogpt_shared.plan import OPENABLE, Goal, expand_all, goal_from_record, read_jsonl

from robogpt_planner.training.dataset import templates
from robogpt_planner.training.dataset.build import check, example
from robogpt_planner.training.dataset.classify import category_of, parse_goals
from robogpt_planner.type_names import SYNONYMS, names

SYSTEM = ("You write training data for a household robot. Given examples, write ONE new, different instruction "
          "and its plan. Format exactly:\nInstruction: <text>\nPlan:\n<Action> <ObjectType>\n... "
          "Actions: Navigate, Pickup, Put, Open, Close, ToggleOn, ToggleOff, Slice. Object types are ALFRED types "
          "such as Apple, CounterTop, Fridge, SinkBasin, DeskLamp.")
_ACTIONS = {a.value.lower(): a for a in Action}
_BY_NAME = {n.lower(): t for t, forms in SYNONYMS.items() for n in forms}


def resolve_type(word: str) -> str | None:
    return canonical_type(word) or _BY_NAME.get(word.strip().lower())


def parse_answer(text: str) -> tuple[str, list[PlanStep]] | str:
    """(instruction, steps), or the reason the answer is unusable."""
    m = re.search(r"instruction\s*:\s*(.+)", text, re.IGNORECASE)
    if not m:
        return "no instruction line"
    instruction = m.group(1).strip()
    body = text[text.lower().find("plan", m.end()) :] if "plan" in text[m.end():].lower() else ""
    steps = []
    for line in body.splitlines()[1:]:
        line = re.sub(r"^\s*(?:\d+[.)]|[-*])\s*", "", line).strip().rstrip(".,")
        if not line:
            continue
        parts = line.split(maxsplit=1)
        action = _ACTIONS.get(parts[0].lower())
        if action is None or len(parts) < 2:
            return f"not in the action list: {line!r}"
        t = resolve_type(parts[1])
        if t is None:
            return f"unknown object type: {parts[1]!r}"
        steps.append(PlanStep(action=action, object=t))
    return (instruction, steps) if steps else "empty plan"


def repair(steps: list[PlanStep]) -> list[PlanStep]:
    """Insert the missing Open/Close around openable receptacles; merge repeated Navigates."""
    out: list[PlanStep] = []
    at, opened = None, set()
    for i, s in enumerate(steps):
        if s.action is Action.NAVIGATE and out and out[-1].action is Action.NAVIGATE and out[-1].object == s.object:
            continue
        if s.action is Action.NAVIGATE:
            at = s.object
        if s.action in (Action.PUT, Action.PICKUP) and at in OPENABLE and at != s.object and at not in opened \
                and at != "Box":
            out.append(PlanStep(action=Action.OPEN, object=at))
            opened.add(at)
            nxt = steps[i + 1] if i + 1 < len(steps) else None
            out.append(s)
            if not (nxt and nxt.action is Action.CLOSE and nxt.object == at) and at != "Microwave":
                out.append(PlanStep(action=Action.CLOSE, object=at))
                opened.discard(at)
            continue
        if s.action is Action.OPEN:
            opened.add(s.object)
        if s.action is Action.CLOSE:
            opened.discard(s.object)
        out.append(s)
    return out


def named(instruction: str, type_name: str) -> bool:
    text = instruction.lower()
    forms = names(type_name) or (type_name.lower(),)
    base = type_name.removesuffix("Sliced")
    return any(f in text for f in forms) or (base != type_name and any(f in text for f in names(base)))


def feedback(answer: str) -> tuple[str, list[Goal], bool] | str:
    """(instruction, goals, repaired) for a usable answer, else the reason it was dropped."""
    parsed = parse_answer(answer)
    if isinstance(parsed, str):
        return parsed
    instruction, steps = parsed
    fixed = repair(steps)
    goals = parse_goals(fixed)
    if goals is None:
        return "the plan is no sequence of known task templates"
    for g in goals:
        for t in (g.object, g.parent, g.mrecep, g.toggle):
            if t and not named(instruction, t):
                return f"the instruction does not name {t}"
    reason = check(goals)
    if reason is not None:
        return f"validator: {reason}"
    return instruction, goals, fixed != steps


class SelfInstruct:
    """Ask an OpenAI-compatible endpoint for new pairs; keep what the feedback accepts."""

    def __init__(self, base_url: str, model: str, *, seed: int = 0, client: httpx.Client | None = None,
                 shots: int = 4, timeout: float = 60.0) -> None:
        self.url = base_url.rstrip("/") + "/chat/completions"
        self.model = model
        self.rng = random.Random(seed)
        self.client = client or httpx.Client(timeout=timeout)
        self.shots = shots
        self.stats: Counter = Counter()

    def _samples(self, alfred: Path) -> list[tuple[str, list[str]]]:
        pool = []
        for r in list(read_jsonl(alfred))[:2000]:
            pool.append((r["instruction"], [s.text for s in expand_all([goal_from_record(r)])]))
        scenes, rng = templates.Scenes(), random.Random(1)
        for category in ("quantity", "hidden", "prefix", "compound"):
            for _ in range(25):
                kwargs = {"alfred": None} if category == "compound" else {}
                text, goals = templates.GENERATORS[category](scenes, rng, **kwargs)
                pool.append((text, [s.text for s in expand_all(goals)]))
        return pool

    def ask(self, shots: list[tuple[str, list[str]]]) -> str:
        user = "\n\n".join(f"Instruction: {t}\nPlan:\n" + "\n".join(p) for t, p in shots) + "\n\nNow a new one."
        body = {"model": self.model, "temperature": 1.0,
                "messages": [{"role": "system", "content": SYSTEM}, {"role": "user", "content": user}]}
        r = self.client.post(self.url, json=body)
        r.raise_for_status()
        return r.json()["choices"][0]["message"]["content"]

    def examples(self, n: int, alfred: str | Path) -> Iterator[tuple[dict, list[Goal]]]:
        pool = self._samples(Path(alfred))
        for i in range(n):
            try:
                answer = self.ask(self.rng.sample(pool, self.shots))
            except (httpx.HTTPError, KeyError, IndexError, ValueError) as exc:
                self.stats["endpoint_error"] += 1
                self.stats[f"error: {type(exc).__name__}"] += 1
                continue
            result = feedback(answer)
            self.stats["asked"] += 1
            if isinstance(result, str):
                self.stats["dropped"] += 1
                self.stats[f"drop: {result.split(':')[0]}"] += 1
                continue
            instruction, goals, repaired = result
            self.stats["kept"] += 1
            self.stats["repaired"] += repaired
            row = example(f"self_instruct/{i}", category_of(goals, len(expand_all(goals))), "self_instruct",
                          instruction, [], goals)
            yield row, goals

    def report(self) -> str:
        return json.dumps(dict(self.stats))
