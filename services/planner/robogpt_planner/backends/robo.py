"""`robo`: our own planner model (MiniLM encoder + small goal decoder, trained here; model/).

The weights (`weights/planner.safetensors` + `planner.json`) load in the background at start-up;
until then `is_ready()` is False (so /readyz is 503), and a request gets `BackendUnavailable`
(503). Missing or mismatched weights keep the backend unavailable with a message saying how to
train them. Decoding is constrained (model/constrained_decode.py) and every plan passes the
symbolic validator (plan_validator.py); an instruction that names no known object (typos
allowed), that the model reads only as a pure guess, or whose best readings break a rule, gets
`UnplannableInstruction` (422), never an invalid step. Goal only, the instruction's structure
(`model/structure.py`) replaces the decoder's reading where it says more than one plain ALFRED
goal can (`_settled`); a decoded program naming an object the text never does is refused
(422, `detail.reason` "unsupported_goal").
"""

from __future__ import annotations

import asyncio
import difflib
import hashlib
import math
import re
import threading
from collections.abc import Sequence
from functools import cache
from pathlib import Path

from robogpt_shared.contracts.planner import BackendUnavailable, PlanRequest, UnplannableInstruction
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.plan import TaskType

from robogpt_planner.backends.base import BackendPlan
from robogpt_planner.subgoal_text import subgoals

# below this mean log-probability per decoded goal the reading is a pure guess: answer 422
MIN_GOAL_LOG_PROB = math.log(1e-4)
_WORD = re.compile(r"[a-z]+")


@cache
def _name_words() -> frozenset[str]:
    """Every word of every name the ontology types go by ("sponge", "counter", "fridge", ...)."""
    from robogpt_shared.ontology import load_ontology

    from robogpt_planner.type_names import names, plain_name

    words = set()
    for t in load_ontology().objects:
        for n in (*names(t), plain_name(t)):
            words |= {w for w in _WORD.findall(n.lower()) if len(w) >= 3}
    return frozenset(words - {"the", "and", "with", "set", "off", "top"})


def mentions_an_object(text: str) -> bool:
    """Whether the text names some household object, allowing a typo ("spnge", "countr")."""
    vocab = _name_words()
    for w in _WORD.findall(text.lower()):
        if len(w) < 3:
            continue
        if w in vocab or w.rstrip("s") in vocab or (len(w) >= 4 and difflib.get_close_matches(w, vocab, n=1, cutoff=0.8)):
            return True
    return False


def model_input(request: PlanRequest) -> tuple[str, str, list[str] | None]:
    """What the model reads: the instruction (the decoder's input), the environment prefix and the
    instruction (the structure's and the environment's), and the steps, if any."""
    instruction = request.instruction.strip()
    text = instruction
    if request.prefix and request.prefix.strip():
        text = f"{request.prefix.strip()} {text}"
    steps = [s for s in request.steps or () if s.strip()] or None
    return instruction, text, steps


class RoboBackend:
    name = "robo"

    def __init__(self, weights_dir: Path | None = None, threads: int = 1,
                 template_models: tuple[Path, Path] | None = None) -> None:
        from robogpt_planner.model.weights import DEFAULT_DIR

        self.weights_dir = Path(weights_dir or DEFAULT_DIR)
        self.threads = threads
        self.template_models = template_models
        self.model = f"robo@{self.weights_dir}"
        self._model = None
        self._error: str | None = None
        self._lock = threading.Lock()

    async def warmup(self) -> None:
        try:
            self._model = await asyncio.to_thread(self._load)
        except ServiceError as exc:
            self._error = exc.message
            raise
        except (OSError, ValueError, RuntimeError, KeyError) as exc:
            self._error = f"robo weights not loadable from {self.weights_dir}: {exc}"
            raise BackendUnavailable(self._error) from exc

    def _load(self):
        from robogpt_planner.model.predictor import RoboModel
        from robogpt_planner.model.weights import WEIGHTS, WeightsError

        try:
            model = RoboModel(self.weights_dir, threads=self.threads, template_models=self.template_models)
        except WeightsError as exc:
            raise BackendUnavailable(str(exc)) from exc
        h = hashlib.sha256((self.weights_dir / WEIGHTS).read_bytes())
        for extra in sorted(self.weights_dir.glob("reader*")):  # the readers and their fusion weights
            h.update(extra.read_bytes())
        digest = h.hexdigest()[:12]
        self.model = f"robo-minilm-goal-decoder@{digest}"
        model.predict("Put the apple in the fridge.")  # warm the kernels before readiness
        return model

    def is_ready(self) -> bool:
        return self._model is not None

    def not_ready_reason(self) -> str | None:
        if self._model is not None:
            return None
        return self._error or "loading the robo weights"

    def _predict(self, instruction: str, text: str, steps: list[str] | None):
        from robogpt_planner.model.constrained_decode import NoValidPlan

        with self._lock:  # one forward pass at a time: torch threads are set per process
            try:
                pred = self._model.predict(instruction, steps)
            except NoValidPlan as exc:
                pred = exc
        return _settled(text, steps, pred)

    def _checked(self, request: PlanRequest) -> tuple[str, str, list[str] | None]:
        """The model's input (`model_input`) of a request; 422 when it names no known object."""
        instruction, text, steps = model_input(request)
        if not mentions_an_object(" ".join([text, *(steps or ())])):
            raise UnplannableInstruction("the instruction names no object the robot knows")
        return instruction, text, steps

    @staticmethod
    def _answer(pred) -> BackendPlan:
        if pred.log_prob / max(1, len(pred.goals)) < MIN_GOAL_LOG_PROB:
            raise UnplannableInstruction(
                "the instruction does not clearly ask for a task the robot knows (low model confidence)",
                detail={"log_prob": round(pred.log_prob, 3)},
            )
        return BackendPlan(steps=list(pred.steps), subgoals=subgoals(pred.steps))

    async def plan(self, request: PlanRequest) -> BackendPlan:
        if self._model is None:
            raise BackendUnavailable(self.not_ready_reason() or "not ready")
        return self._answer(await asyncio.to_thread(self._predict, *self._checked(request)))

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        """All requests' MiniLM passes batched (`RoboModel.predict_batch`); errors stay per item."""
        if self._model is None:
            raise BackendUnavailable(self.not_ready_reason() or "not ready")
        out: list[BackendPlan | ServiceError | None] = [None] * len(requests)
        todo: list[tuple[int, tuple[str, str, list[str] | None]]] = []
        for i, request in enumerate(requests):
            try:
                todo.append((i, self._checked(request)))
            except ServiceError as exc:
                out[i] = exc

        def run():
            with self._lock:
                return self._model.predict_batch([(instruction, steps) for _, (instruction, _, steps) in todo])

        for (i, (_, text, steps)), pred in zip(todo, await asyncio.to_thread(run), strict=True):
            try:
                out[i] = self._answer(_settled(text, steps, pred))
            except ServiceError as exc:
                out[i] = exc
        return out


def _structural(goals) -> bool:
    """What one plain ALFRED goal cannot say: several different goals (or several objects, unless one
    could carry another: ALFRED says "a cup and a spoon into the sink" of the spoon in the cup), three or more objects, two
    objects other than placed (ALFRED's pick_two is a plain placement), a closed container to open
    first, a stove / bathtub, an object already sliced."""
    return len({(g.task_type, g.parent, g.toggle) for g in goals}) > 1 or _unnested(goals) or any(
        (g.count or 0) > 2 or ((g.count or 0) > 1 and g.task_type is not TaskType.PICK_AND_PLACE_SIMPLE)
        or g.container or g.heat_source != "Microwave" or g.basin != "SinkBasin"
        or g.object.endswith("Sliced") for g in goals)


def _unnested(goals) -> bool:
    """Goals of several objects, none of which ALFRED's annotators could mean inside another: no
    movable receptacle that takes another of them (or a kind of it: "a glass and a knife" is a
    butter knife in a cup), and no knife beside a food it could slice ("a knife with an apple")."""
    from robogpt_shared.ontology import load_ontology

    from robogpt_planner.model.segments import MRECEPS
    from robogpt_planner.model.structure import KNIVES

    onto = load_ontology()
    objects = {g.object for g in goals}

    def kinds(t: str) -> list[str]:
        return [x for x in onto.objects if x.endswith(t)]

    nested = any(a in MRECEPS and any(onto.accepts(a, k) for k in kinds(b)) for a in objects for b in objects if a != b)
    slicing = bool(objects & KNIVES) and any(onto.objects[t].sliceable for t in objects if t in onto.objects)
    return len(objects) > 1 and not nested and not slicing


def _settled(text: str, steps: list[str] | None, pred):
    """The decoder's reading, or the structure's (`model/structure.py`) where the text's structure
    says more than one plain ALFRED goal (several goals, a count, a container, an environment) or the
    text is several sentences (a statement, a story, step-by-step lines in one goal: ALFRED's goals,
    which the decoder learnt, are one sentence; it read "Pick the mug up and take it to the shelf" after
    "Go left to the desk" as a placement on the desk, and heated a cup after "The window is open").
    Goal only: with steps, the decoder reads them. Raises `UnplannableInstruction` when neither
    gives a plan, or when the decoder's program names an object the text never does and the
    structure has no reading (refuse rather than invent)."""
    from robogpt_shared.plan import adapt, expand_all, parse_environment

    from robogpt_planner.model.constrained_decode import NoValidPlan, alfred_like
    from robogpt_planner.model.predictor import Prediction, goal_text, one_sentence
    from robogpt_planner.model.structure import named_types, read_structure

    goals = None if steps else read_structure(text)
    failed = isinstance(pred, NoValidPlan)
    several = not one_sentence(goal_text(text))  # "Hi robot, could you ...? Thanks!" is one
    if goals is not None and (failed or _structural(goals) or not alfred_like(pred) or several):
        return Prediction(goals, expand_all(goals), 0.0, getattr(pred, "seconds", 0.0))
    if failed:
        raise UnplannableInstruction(f"no valid plan for this instruction: {pred}",
                                     detail={"reason": "no_valid_plan"})
    if len(pred.goals) > 1 and not steps:
        named = named_types(text)
        unsupported = [g.object for g in pred.goals if g.object not in named]
        if unsupported:
            raise UnplannableInstruction(
                "the plan would hold a goal the instruction does not ask for",
                detail={"reason": "unsupported_goal", "objects": unsupported})
    env = parse_environment(text)
    if env.constrains and not steps:  # what the text says of the room applies to the decoder's goals too
        adapted = [adapt(g, env) for g in pred.goals]
        if adapted != list(pred.goals):
            return Prediction(adapted, expand_all(adapted), pred.log_prob, getattr(pred, "seconds", 0.0))
    return pred


def create(settings) -> RoboBackend:
    """The registry's factory. `robo_weights` / `robo_threads` (and the template classifiers, which
    the robo model's fusion reads) are read when the settings have them."""
    goal, steps = getattr(settings, "template_goal_model", None), getattr(settings, "template_steps_model", None)
    return RoboBackend(getattr(settings, "robo_weights", None), int(getattr(settings, "robo_threads", 1) or 1),
                       (Path(goal), Path(steps)) if goal and steps else None)
