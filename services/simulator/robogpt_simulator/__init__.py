"""RoboGPT built-in household simulator (ALFRED floor plans, AI2-THOR actions)."""

__version__ = "0.1.0"
