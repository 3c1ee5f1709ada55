"""The `learned` backend: committed weights, frames rendered by the built-in simulator (the CLI's
builder: perception itself takes frames as arrays) with the textured appearance, the service running on
RGB alone, the flat-colour baseline, and tiny seeded / resumed training runs."""

import json
import shutil
import uuid

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the learned backend needs the `learned` extra (torch)")
pytest.importorskip("robogpt_simulator", reason="frames come from the built-in simulator")

from fastapi.testclient import TestClient
from robogpt_cli.builders import perception_frames as frames_builder
from robogpt_perception.backends import build_backend
from robogpt_perception.frames import decode_frame
from robogpt_perception.learned import data, flat_colour, model
from robogpt_perception.learned.evaluate import calibrate_confirm, evaluate
from robogpt_perception.learned.train import TrainConfig, train
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import FrameRequest
from robogpt_simulator.appearance import appearance_seed, appearance_split
from robogpt_simulator.scene import HELD_OUT_FLOOR_PLANS

# the committed (flat-colour) weights on these 8 unseen_test frames: flat frames, then textured ones
FLAT_MIOU_FLOOR = 0.9
FLAT_ABS_REL_CEILING = 0.45
TEXTURED_MIOU_CEILING = 0.2


@pytest.fixture(scope="module")
def eval_frames():
    return frames_builder.evaluation_frames(views_per_world=2, worlds_per_plan=1, seed=99)


@pytest.fixture(scope="module")
def flat_frames():
    return frames_builder.evaluation_frames(appearance="flat", views_per_world=2, worlds_per_plan=1, seed=99)


def _miou(pred: np.ndarray, gt: np.ndarray) -> float:
    return float(np.mean([((pred == k) & (gt == k)).sum() / ((pred == k) | (gt == k)).sum() for k in np.unique(gt)]))


def test_sets_come_from_disjoint_floor_plans_and_appearance_seeds():
    assert data.is_held_out("FloorPlan10") and data.is_held_out("FloorPlan405")
    assert not data.is_held_out("FloorPlan11")
    card = json.loads((model.default_weights_dir() / "card.json").read_text())
    assert card["classes"] == list(model.classes())
    assert all(not data.is_held_out(w.floor_plan.name)
               for w in frames_builder.worlds(held_out=False, splits=("valid_seen",)))
    for split, shipped in frames_builder.UNSEEN.items():
        plans = {w.floor_plan.name for w in frames_builder.set_worlds(split, worlds_per_plan=1)}
        assert plans == set(HELD_OUT_FLOOR_PLANS[shipped])
    # world k of a set: appearance_seed(set, k); every 6th training world flat when asked
    assert frames_builder.appearance_of("eval", "textured", 3).seed == appearance_seed("eval", 3)
    assert appearance_split(frames_builder.appearance_of("valid", "textured", 0).seed) == "valid"
    assert frames_builder.appearance_of("train", "textured", 5, flat_every=6).mode == "flat"
    assert frames_builder.appearance_of("train", "textured", 4, flat_every=6).seed == appearance_seed("train", 4)
    assert frames_builder.appearance_of("eval", "flat", 4).mode == "flat"


def test_eval_frames_say_their_seeds_and_carry_instances(eval_frames):
    assert len(eval_frames) == 8 and eval_frames.rgb.shape[1:] == (300, 300, 3)
    assert set(eval_frames.floor_plans) == set(HELD_OUT_FLOOR_PLANS["unseen_test"])
    assert [appearance_split(s) for s in eval_frames.appearance_seeds] == ["eval"] * 8
    assert eval_frames.instances is not None and eval_frames.instances.shape == eval_frames.labels.shape
    # the labels are the instances' types
    k = int(np.argmax(eval_frames.instances[0].ravel()))
    assert eval_frames.labels[0].ravel()[k] > 0


def test_the_floor_prior_is_the_depth_of_the_floor():
    # bottom-centre ray at horizon 30: 60 degrees down, 30 off-axis: planar depth = eye height
    prior = model.ray_prior([30.0], [g.CAMERA_HEIGHT], side=150)
    assert float(prior[0, 1, -1, 75].exp()) == pytest.approx(g.CAMERA_HEIGHT, rel=0.02)
    assert float(prior[0, 1, 0, 75].exp()) == pytest.approx(model.MAX_DEPTH)  # above the horizon: no floor
    frames = frames_builder.build("eval", views_per_world=1, seed=5, side=150, max_worlds=1)
    floor = frames.labels[0] == 0
    rendered = frames.depth[0][floor]
    expected = model.ray_prior(frames.horizons[:1], frames.camera_heights[:1])[0, 1].exp().numpy()[floor]
    assert np.isclose(rendered, expected, rtol=0.01).mean() > 0.3  # background is floor or walls


def test_the_committed_flat_colour_net_is_exact_on_flat_frames_and_fails_on_textured_ones(eval_frames, flat_frames):
    seg, depth, card = model.load()
    assert card["segmentation"] == flat_colour.SEG_KIND
    assert np.array_equal(flat_frames.labels, eval_frames.labels)  # the same poses: only the RGB differs
    labels, d = model.predict(seg, depth, torch.from_numpy(flat_frames.rgb), (300, 300), flat_frames.horizons,
                              flat_frames.camera_heights)
    ok = flat_frames.depth > 0
    abs_rel = float((np.abs(d.numpy()[ok] - flat_frames.depth[ok]) / flat_frames.depth[ok]).mean())
    assert abs_rel < FLAT_ABS_REL_CEILING, abs_rel
    assert _miou(labels.numpy(), flat_frames.labels) > FLAT_MIOU_FLOOR
    labels, _ = model.predict(seg, depth, torch.from_numpy(eval_frames.rgb), (300, 300), eval_frames.horizons,
                              eval_frames.camera_heights)
    assert _miou(labels.numpy(), eval_frames.labels) < TEXTURED_MIOU_CEILING


def test_evaluate_reports_types_instances_depth_seeds_and_floor_plans(flat_frames, eval_frames):
    result = evaluate(flat_frames)
    assert set(result["floor_plans"]) == set(HELD_OUT_FLOOR_PLANS["unseen_test"])
    assert all(s is None for seeds in result["appearance_seeds"].values() for s in seeds)  # flat
    assert result["miou"] > FLAT_MIOU_FLOOR and result["instance_ap50"] > 0.5 and result["gt_instances"] > 8
    assert 0 < result["depth_delta_1_25"] <= 1 and result["depth_abs_rel"] > 0
    assert set(result["per_class_ap50"]) <= set(result["per_class_iou"])
    assert "confirm" not in result  # the shipped card has no calibrated threshold
    textured = evaluate(eval_frames)
    assert all(appearance_split(s) == "eval" for seeds in textured["appearance_seeds"].values() for s in seeds)
    assert textured["instance_ap50"] < result["instance_ap50"]


def test_the_service_maps_from_rgb_alone(redis_url, flat_frames):
    eval_frames = flat_frames
    settings = PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:", backend="learned")
    with TestClient(create_app(settings)) as client:
        for _ in range(200):
            if client.get("/readyz").status_code == 200:
                break
            import time

            time.sleep(0.05)
        assert client.get("/readyz").status_code == 200
        assert client.post("/episodes/L/map", json={}).json()["backend"] == "learned"
        pose = {"x": 0.0, "z": 0.0, "horizon": float(eval_frames.horizons[0]),
                "camera_height": float(eval_frames.camera_heights[0])}
        body = {"rgb": g.encode_rgb(eval_frames.rgb[0]), "pose": pose, "step": 0}
        r = client.post("/episodes/L/frames", json=body)
        assert r.status_code == 200, r.text
        truth = {model.classes()[k] for k in np.unique(eval_frames.labels[0]) if k}
        assert set(r.json()["inventory"]) & truth
        assert client.get("/episodes/L/map").json()["frames"] == 1


def test_backend_observation_has_frame_shape(eval_frames):
    backend = build_backend("learned")
    backend.warmup()
    req = FrameRequest(rgb=g.encode_rgb(eval_frames.rgb[1]), step=0,
                       pose=g.Pose(x=0, z=0, horizon=float(eval_frames.horizons[1])))
    obs = backend.perceive(decode_frame(req))
    assert obs.depth.shape == obs.instance_ids.shape == (300, 300)
    assert obs.depth.dtype == np.float32 and (obs.depth > 0).all()
    assert set(obs.instance_types.values()) <= set(model.classes()[1:])


def test_weights_for_another_class_list_are_refused(tmp_path):
    shutil.copytree(model.default_weights_dir(), tmp_path / "w")
    card_path = tmp_path / "w" / "card.json"
    card = json.loads(card_path.read_text())
    card["classes"] = card["classes"][:-1]
    card_path.write_text(json.dumps(card))
    with pytest.raises(ValueError, match="class list"):
        model.load(tmp_path / "w")


def test_training_is_seeded_resumable_and_writes_loadable_weights(tmp_path):
    cfg = TrainConfig(epochs=2, max_worlds=3, views_per_world=1, batch=2, crop=32, checkpoint_every=1, threads=1,
                      flat_every=3)
    frames = frames_builder.training_frames(cfg)
    assert frames.appearance_seeds == [appearance_seed("train", 0), appearance_seed("train", 1), None]
    quiet = {"log": lambda _: None}
    valid = frames_builder.validation_frames(views_per_world=1, max_worlds=2)
    card = train(tmp_path / "a", frames, cfg, checkpoint=tmp_path / "a.pt",
                 calibrate=lambda net: calibrate_confirm(net, net, valid), **quiet)
    assert card["steps"] == 4 and card["train_frames"] == 3
    # the confirm threshold comes from unseen_dev frames with validation seeds, never from the eval set
    assert set(card["calibration"]["floor_plans"]) <= set(HELD_OUT_FLOOR_PLANS["unseen_dev"])
    assert all(appearance_split(s) == "valid" for v in card["calibration"]["appearance_seeds"].values() for s in v)
    small = frames_builder.evaluation_frames(views_per_world=1, max_worlds=1)
    assert evaluate(small, tmp_path / "a")["confirm"]["confirm_pixels"] == card["calibration"]["confirm_pixels"]
    assert card["trained_on"] == frames_builder.source("train", "textured", 3)
    seg, depth, loaded = model.load(tmp_path / "a")
    assert seg is depth and loaded["train_frames"] == 3
    labels, d = model.predict(seg, depth, torch.zeros((1, 300, 300, 3), dtype=torch.uint8), (300, 300),
                              [30.0], [1.576])
    assert labels.shape == d.shape == (1, 300, 300)
    # the same seed: the same weights; killed after step 2 and resumed: the same weights again
    train(tmp_path / "b", frames, cfg, **quiet)

    def killed_at_step_3(line: str) -> None:
        if line.startswith("step 3/"):
            raise KeyboardInterrupt  # the checkpoint on disk holds step 2

    with pytest.raises(KeyboardInterrupt):
        train(tmp_path / "c", frames, cfg, checkpoint=tmp_path / "c.pt", log=killed_at_step_3)
    assert torch.load(tmp_path / "c.pt", weights_only=False)["step"] == 2
    resumed = train(tmp_path / "c", frames, cfg, checkpoint=tmp_path / "c.pt", resume=True, **quiet)
    assert resumed["steps"] == 4
    # the same up to float summation order, which Adam's first steps (about lr * sign(gradient) each)
    # can turn into up to lr per step on weights whose gradient is ~0: compare the losses, and the
    # weights within that bound
    a = model.load(tmp_path / "a")[0].state_dict()
    history = [h[k] for h in card["history"] for k in ("ce", "log_depth_l1")]
    for other in ("b", "c"):
        loaded = model.load(tmp_path / other)[2]
        assert [h[k] for h in loaded["history"] for k in ("ce", "log_depth_l1")] == pytest.approx(history, rel=1e-2)
        for name, value in model.load(tmp_path / other)[0].state_dict().items():
            assert torch.allclose(a[name], value, atol=4 * cfg.lr + 1e-3), (other, name)
    with pytest.raises(ValueError, match="another config"):
        train(tmp_path / "d", frames, TrainConfig(**{**cfg.__dict__, "lr": 1e-4}), checkpoint=tmp_path / "a.pt",
              resume=True, **quiet)
