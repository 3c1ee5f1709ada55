"""RoboGPT perception service: frames -> (segmentation, depth) -> the episode's global semantic map."""

__version__ = "0.1.0"
