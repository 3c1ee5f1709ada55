"""The `learned` backend: committed weights, frames rendered by the built-in simulator (the CLI's
builder: perception itself takes frames as arrays), the service running on RGB alone, and a tiny
end-to-end training run."""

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
from robogpt_perception.learned import data, model
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import FrameRequest

# the committed weights give 1.0 pixel accuracy, 1.0 mIoU and ~0.25 abs-rel on these 8 held-out frames
ACCURACY_FLOOR = 0.95
MIOU_FLOOR = 0.9
ABS_REL_CEILING = 0.45


@pytest.fixture(scope="module")
def held_out_frames():
    return frames_builder.build(held_out=True, views_per_world=2, seed=99, side=None, max_worlds=4)


def test_held_out_plans_are_never_trained_on():
    assert data.is_held_out("FloorPlan10") and data.is_held_out("FloorPlan405")
    assert not data.is_held_out("FloorPlan11")
    card = json.loads((model.default_weights_dir() / "card.json").read_text())
    assert card["classes"] == list(model.classes())
    assert all(not data.is_held_out(w.floor_plan.name)
               for w in frames_builder.worlds(held_out=False, splits=("valid_seen",)))


def test_the_floor_prior_is_the_depth_of_the_floor():
    # bottom-centre ray at horizon 30: 60 degrees down, 30 off-axis: planar depth = eye height
    prior = model.ray_prior([30.0], [g.CAMERA_HEIGHT], side=150)
    assert float(prior[0, 1, -1, 75].exp()) == pytest.approx(g.CAMERA_HEIGHT, rel=0.02)
    assert float(prior[0, 1, 0, 75].exp()) == pytest.approx(model.MAX_DEPTH)  # above the horizon: no floor
    # and it agrees with the simulator's rendered floor
    frames = frames_builder.build(held_out=True, views_per_world=1, seed=5, side=150, max_worlds=1)
    floor = frames.labels[0] == 0
    rendered = frames.depth[0][floor]
    expected = model.ray_prior(frames.horizons[:1], frames.camera_heights[:1])[0, 1].exp().numpy()[floor]
    on_floor = np.isclose(rendered, expected, rtol=0.01)
    assert on_floor.mean() > 0.3  # background pixels are floor or walls; the floor ones match exactly


def test_committed_weights_segment_and_measure_held_out_frames(held_out_frames):
    seg, depth, _ = model.load()
    labels, d = model.predict(seg, depth, torch.from_numpy(held_out_frames.rgb), (300, 300),
                              held_out_frames.horizons, held_out_frames.camera_heights)
    gt = held_out_frames.labels
    accuracy = float((labels.numpy() == gt).mean())
    ok = held_out_frames.depth > 0
    abs_rel = float((np.abs(d.numpy()[ok] - held_out_frames.depth[ok]) / held_out_frames.depth[ok]).mean())
    assert accuracy > ACCURACY_FLOOR, accuracy
    assert abs_rel < ABS_REL_CEILING, abs_rel
    present = np.unique(gt)
    ious = [((labels.numpy() == k) & (gt == k)).sum() / ((labels.numpy() == k) | (gt == k)).sum() for k in present]
    assert np.mean(ious) > MIOU_FLOOR, dict(zip(present, ious, strict=True))
    # full resolution: objects of under 100 pixels are found too
    small = [k for k in present if k and 0 < (gt == k).sum(axis=(1, 2)).max() < 100]
    for k in small:
        assert ((labels.numpy() == k) & (gt == k)).sum() > 0, model.classes()[k]
    # an untrained network of the same shape does much worse: the weights carry the skill
    blank = model.PixelNet(len(model.classes())).eval()
    chance, _ = model.predict(blank, depth, torch.from_numpy(held_out_frames.rgb), (300, 300),
                              held_out_frames.horizons, held_out_frames.camera_heights)
    assert float((chance.numpy() == gt).mean()) < accuracy - 0.2


def test_segmentation_survives_a_little_colour_noise(held_out_frames):
    # PixelNet is trained on colours jittered by up to 4 levels; exact colours would break at once
    seg, _, _ = model.load()
    rng = np.random.default_rng(7)
    noisy = np.clip(held_out_frames.rgb.astype(np.int16) + rng.integers(-4, 5, held_out_frames.rgb.shape), 0, 255)
    labels = model.segment(seg, noisy.astype(np.uint8))
    gt = held_out_frames.labels
    ious = [((labels == k) & (gt == k)).sum() / ((labels == k) | (gt == k)).sum() for k in np.unique(gt)]
    assert np.mean(ious) > 0.9, np.mean(ious)


def test_the_service_maps_from_rgb_alone(redis_url, held_out_frames):
    settings = PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:", backend="learned")
    with TestClient(create_app(settings)) as client:
        for _ in range(200):
            if client.get("/readyz").status_code == 200:
                break
            import time

            time.sleep(0.05)
        assert client.get("/readyz").status_code == 200
        assert client.post("/episodes/L/map", json={}).json()["backend"] == "learned"
        pose = {"x": 0.0, "z": 0.0, "horizon": float(held_out_frames.horizons[0]),
                "camera_height": float(held_out_frames.camera_heights[0])}
        body = {"rgb": g.encode_rgb(held_out_frames.rgb[0]), "pose": pose, "step": 0}
        r = client.post("/episodes/L/frames", json=body)
        assert r.status_code == 200, r.text
        truth = {model.classes()[k] for k in np.unique(held_out_frames.labels[0]) if k}
        assert set(r.json()["inventory"]) & truth
        assert client.get("/episodes/L/map").json()["frames"] == 1


def test_backend_observation_has_frame_shape(held_out_frames):
    backend = build_backend("learned")
    backend.warmup()
    req = FrameRequest(rgb=g.encode_rgb(held_out_frames.rgb[1]), step=0,
                       pose=g.Pose(x=0, z=0, horizon=float(held_out_frames.horizons[1])))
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


def test_a_tiny_training_run_writes_loadable_weights(tmp_path):
    from robogpt_perception.learned.train import TrainConfig, train

    cfg = TrainConfig(epochs=1, max_worlds=2, views_per_world=1, batch=2, crop=32)
    card = train(tmp_path / "w", lambda: frames_builder.training_frames(cfg), cfg, log=lambda _: None)
    assert card["steps"] == 1 and card["train_frames"] == 2
    assert card["trained_on"] == frames_builder.source(held_out=False)
    seg, depth, loaded = model.load(tmp_path / "w")
    assert loaded["train_frames"] == 2
    labels, d = model.predict(seg, depth, torch.zeros((1, 300, 300, 3), dtype=torch.uint8), (300, 300), [30.0], [1.576])
    assert labels.shape == d.shape == (1, 300, 300)
    # --keep-depth: a new segmentation net beside the same depth net
    cfg = TrainConfig(max_worlds=2, views_per_world=1, pixel_steps=5, seed=1)
    kept = train(tmp_path / "k", frames_builder.training_frames(cfg), cfg, log=lambda _: None,
                 keep_depth=tmp_path / "w")
    assert kept["depth_kept_from"] == str(tmp_path / "w") and kept["pixel_net"]["steps"] == 5
    _, depth_k, _ = model.load(tmp_path / "k")
    for (name, a), b in zip(depth.state_dict().items(), depth_k.state_dict().values(), strict=True):
        assert torch.equal(a, b), name



def test_perception_eval_command_prints_json():
    from robogpt_cli.commands.perception import app
    from typer.testing import CliRunner

    result = CliRunner().invoke(app, ["eval", "--json", "--max-worlds", "2", "--views", "1"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output[result.output.index("{"):])
    assert report["frames"] == 2 and 0 < report["pixel_accuracy"] <= 1
    assert report["per_class_iou"]["background"] > 0.5 and report["depth_abs_rel"] > 0
    table = CliRunner().invoke(app, ["eval", "--max-worlds", "1", "--views", "1"])
    assert table.exit_code == 0 and "mIoU" in table.output
