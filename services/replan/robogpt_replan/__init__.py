"""RoboGPT Re-Plan: replace a target the robot cannot find with the most similar confirmed object."""

__version__ = "0.1.0"
