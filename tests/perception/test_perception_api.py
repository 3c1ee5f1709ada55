"""The HTTP surface: TestClient(create_app(settings)) over a real Redis; bad input is a 4xx with a
code and leaves the stored map unchanged."""

import base64
import uuid

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.synthetic import Box, frame_payload
from robogpt_shared import geometry as g

TABLE = Box(3, "DiningTable", (-1.0, 0.0, 1.4), (0.0, 0.7, 2.2))
APPLE = Box(4, "Apple", (-0.6, 0.7, 1.7), (-0.5, 0.8, 1.8))
FRIDGE = Box(2, "Fridge", (0.5, 0.0, 2.0), (1.3, 1.8, 2.6))
POSE = g.Pose(x=0.0, z=0.0, horizon=30)


@pytest.fixture
def client(redis_url):
    settings = PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:", map_size=200)
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture
def episode(client):
    assert client.post("/episodes/ep1/map", json={"targets": ["Apple"]}).status_code == 201
    r = client.post("/episodes/ep1/frames", json=frame_payload(POSE, [TABLE, APPLE, FRIDGE], 0))
    assert r.status_code == 200, r.text
    return "ep1"


def test_readyz_checks_redis(client):
    assert client.get("/readyz").status_code == 200
    assert client.get("/livez").json()["status"] == "alive"


def test_frame_map_json_png_and_delete(client, episode):
    r = client.post(f"/episodes/{episode}/frames",
                    json=frame_payload(g.Pose(x=0.25, z=0.0, rotation=90, horizon=30), [TABLE, APPLE, FRIDGE], 1))
    body = r.json()
    assert r.status_code == 200 and body["version"] == 2 and body["step"] == 1
    assert {"Apple", "DiningTable", "Fridge"} <= set(body["inventory"])
    m = client.get(f"/episodes/{episode}/map").json()
    assert m["size"] == 200 and m["resolution"] == 0.05 and m["origin"] == [0.0, 0.0]
    assert m["frames"] == 2 and m["path"] == [[0.0, 0.0], [0.25, 0.0]] and m["agent"]["rotation"] == 90
    grid = np.unpackbits(np.frombuffer(__import__("zlib").decompress(base64.b64decode(m["grid"])), np.uint8))
    grid = grid[: len(m["channels"]) * 200 * 200].reshape(len(m["channels"]), 200, 200)
    fridge = m["channels"].index("Fridge")
    blob = next(o for o in m["objects"] if o["object_type"] == "Fridge")
    assert grid[fridge][tuple(blob["cell"])] == 1
    assert 0.4 < blob["centroid"][0] < 1.4 and 1.9 < blob["centroid"][1] < 2.7
    png = client.get(f"/episodes/{episode}/map", headers={"Accept": "image/png"})
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    image = cv2.imdecode(np.frombuffer(png.content, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None and min(image.shape[:2]) >= 200
    assert (image == (0, 0, 220)).all(axis=-1).any()  # the agent is drawn
    d = client.delete(f"/episodes/{episode}/map")
    assert d.status_code == 200 and d.json() == {"episode_id": episode, "deleted": True}
    assert client.get(f"/episodes/{episode}/map").json()["error"]["code"] == "unknown_episode"
    assert client.delete(f"/episodes/{episode}/map").status_code == 404


def test_create_is_idempotent_and_conflicts_on_another_configuration(client):
    assert client.post("/episodes/e/map", json={"targets": ["Mug"]}).status_code == 201
    again = client.post("/episodes/e/map", json={"targets": ["Mug"]})
    assert again.status_code == 200 and again.json()["created"] is False
    other = client.post("/episodes/e/map", json={"targets": ["Apple"]})
    assert other.status_code == 409 and other.json()["error"]["code"] == "map_exists"
    bad = client.post("/episodes/f/map", json={"targets": ["Unicorn"]})
    assert bad.status_code == 422 and bad.json()["error"]["code"] == "unknown_object_type"
    assert client.post("/episodes/f/map", json={"scene": "FloorPlan999"}).json()["error"]["code"] == "unknown_scene"


def _nan_depth(p):
    depth = g.decode_depth(p["depth"], (300, 300)).copy()
    depth[10, 10] = np.nan
    p["depth"] = g.encode_depth(depth)


def _small_rgb(p):
    p["rgb"] = g.encode_rgb(np.zeros((100, 300, 3), np.uint8))


def _short_depth(p):
    p["depth"] = g.encode_depth(np.ones((299, 300), np.float32))


def _not_png(p):
    p["rgb"] = base64.b64encode(b"GIF89a" + b"\0" * 100).decode()


def _not_base64(p):
    p["segmentation"] = "%%% not base64 %%%"


def _unlisted_id(p):
    p["instances"] = [i for i in p["instances"] if i["id"] != 4]


def _duplicate_id(p):
    p["instances"].append(dict(p["instances"][0]))


def _off_map(p):
    p["pose"]["x"] = 50.0


def _no_depth(p):
    del p["depth"]


def _unknown_field(p):
    p["colour"] = "blue"


def _negative_step(p):
    p["step"] = -1


def _seg_is_rgb(p):
    p["segmentation"] = p["rgb"]


@pytest.mark.parametrize(("mutate", "status", "code"), [
    (_nan_depth, 422, "invalid_depth"),
    (_small_rgb, 422, "frame_shape_mismatch"),
    (_short_depth, 422, "frame_shape_mismatch"),
    (_not_png, 422, "invalid_image"),
    (_not_base64, 422, "invalid_image"),
    (_seg_is_rgb, 422, "invalid_image"),
    (_unlisted_id, 422, "unknown_instance"),
    (_duplicate_id, 422, "duplicate_instance"),
    (_off_map, 422, "pose_off_map"),
    (_no_depth, 422, "missing_ground_truth"),
    (_unknown_field, 422, "invalid_input"),
    (_negative_step, 422, "invalid_input"),
])
def test_bad_frames_are_4xx_with_a_code_and_leave_the_map_unchanged(client, episode, mutate, status, code):
    before = client.get(f"/episodes/{episode}/map").json()
    payload = frame_payload(POSE, [TABLE, APPLE], 5)
    mutate(payload)
    r = client.post(f"/episodes/{episode}/frames", json=payload)
    assert r.status_code == status, r.text
    assert r.json()["error"]["code"] == code
    after = client.get(f"/episodes/{episode}/map").json()
    assert after == before


def test_unknown_episode_bad_id_and_malformed_json(client):
    r = client.post("/episodes/ghost/frames", json=frame_payload(POSE, [TABLE], 0))
    assert r.status_code == 404 and r.json()["error"]["code"] == "unknown_episode"
    assert client.get("/episodes/ghost/map").status_code == 404
    assert client.get("/episodes/bad%20id/map").json()["error"]["code"] == "invalid_episode_id"
    r = client.post("/episodes/ghost/frames", content=b"{not json", headers={"Content-Type": "application/json"})
    assert r.status_code == 400 and r.json()["error"]["code"] == "malformed_json"


def test_metrics_count_map_updates(client, episode):
    text = client.get("/metrics").text
    assert "perception_map_update_seconds_count 1.0" in text
    assert "perception_map_conflicts_total 0.0" in text
