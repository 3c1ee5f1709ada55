"""ALFRED in one place: the trajectories the project ships (`dataset`) and what a traj_data says
(`trajectory`). The simulator builds its worlds from these; the orchestrator, the evaluation and
the builders read instructions and reference plans from them."""

from robogpt_shared.alfred.dataset import DEFAULT_DIR, SPLITS, find_trajectory, iter_traj_files, load_split
from robogpt_shared.alfred.trajectory import (
    annotation,
    annotation_indices,
    expert_plan,
    record,
    step_instructions,
)

__all__ = ["DEFAULT_DIR", "SPLITS", "annotation", "annotation_indices", "expert_plan", "find_trajectory",
           "iter_traj_files", "load_split", "record", "step_instructions"]
