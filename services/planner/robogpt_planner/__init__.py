"""RoboPlanner: natural-language instruction → free-text subgoals → canonical plan (spec/plan.md)."""

__version__ = "0.1.0"
