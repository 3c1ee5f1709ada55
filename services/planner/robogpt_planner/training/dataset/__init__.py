"""The planning dataset (`robogpt data build`): ALFRED train with canonical plans, noisy rewrites,
templated examples of the new categories, optional self-instruct pairs; every example checked by
the symbolic validator (robogpt_planner.plan_validator)."""
