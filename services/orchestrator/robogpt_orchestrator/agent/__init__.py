"""The agent: the RoboGPT loop that runs one episode (plan, navigate on the semantic map, act, re-plan)."""
