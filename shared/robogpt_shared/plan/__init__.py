"""The canonical plan (spec/plan.md): expansion of task parameters, environment rules, ALFRED
records, HLP ACC and step accuracy. One definition, used by every planner backend and by evaluation."""

from robogpt_shared.contracts.plan import Action, PlanStep, parse_plan_text, plan_text, step
from robogpt_shared.plan.alfred import (
    goal_from_record,
    is_canonical_plan,
    read_jsonl,
    record_type,
    reference_plan,
)
from robogpt_shared.plan.classify import plan_task_type
from robogpt_shared.plan.environment import Environment, adapt, merge, parse_environment
from robogpt_shared.plan.expand import OPENABLE, Goal, PlanError, TaskType, expand, expand_all
from robogpt_shared.plan.metrics import HlpReport, Score, plans_equal, score, step_accuracy, step_distance

__all__ = [
    "OPENABLE",
    "Action",
    "Environment",
    "Goal",
    "HlpReport",
    "PlanError",
    "PlanStep",
    "Score",
    "TaskType",
    "adapt",
    "expand",
    "expand_all",
    "goal_from_record",
    "is_canonical_plan",
    "merge",
    "parse_environment",
    "parse_plan_text",
    "plan_task_type",
    "plan_text",
    "plans_equal",
    "read_jsonl",
    "record_type",
    "reference_plan",
    "score",
    "step",
    "step_accuracy",
    "step_distance",
]
