"""EpisodeOptions.appearance: a textured episode gets an evaluation appearance seed of its own."""

from __future__ import annotations

from robogpt_shared.appearance import appearance_split
from robogpt_shared.contracts.episode import AlfredTask, EpisodeOptions
from robogpt_orchestrator.tasks import resolve_task

TRAJ = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"


def _seed(trajectory: str, **options) -> int | None:
    return resolve_task(AlfredTask(trajectory=trajectory), [], EpisodeOptions(**options)).reset.appearance_seed


def test_flat_by_default():
    assert _seed(TRAJ) is None and _seed(TRAJ, appearance="flat") is None


def test_textured_takes_an_evaluation_seed_the_same_for_the_same_task_and_seed():
    seed = _seed(TRAJ, appearance="textured")
    assert seed is not None and appearance_split(seed) == "eval"
    assert _seed(TRAJ, appearance="textured") == seed
    assert _seed(TRAJ, appearance="textured", seed=1) != seed


def test_two_tasks_look_different():
    from robogpt_shared.alfred.dataset import load_split

    others = [t for t in list(load_split("valid_seen"))[:5] if t != TRAJ]
    assert len({_seed(t, appearance="textured") for t in [TRAJ, *others]}) == 1 + len(others)
