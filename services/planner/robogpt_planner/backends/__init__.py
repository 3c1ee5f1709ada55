"""Interchangeable planner backends behind one Protocol (`base.PlannerBackend`)."""
