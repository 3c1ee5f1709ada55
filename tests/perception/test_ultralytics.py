"""The `ultralytics` backend on a tiny TorchScript model with ultralytics' segmentation output layout:
(preds (1, 4 + nc + 32, N), protos (1, 32, H/4, W/4)) and its metadata in config.txt.

The tiny model finds red: its first prototype is the input's red excess (pooled to H/4 x W/4), and
its fixed anchors are an Apple box over the left half of the input, a slightly shifted copy with a
lower score (NMS drops it), a Mug box over the right half, a `person` box (no ontology type, dropped)
and a low-score Mug (below conf). A frame with a red square on each side must come out as one Apple
and one Mug, each its own square, in the service's answer and its map."""

import json
import time
import uuid

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the ultralytics backend needs torch")

from fastapi.testclient import TestClient
from robogpt_perception.backends import build_backend
from robogpt_perception.backends.yolo_decode import box_iou, decode, letterbox, nms
from robogpt_perception.frames import decode_frame
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import FrameRequest
from torch import nn
from torch.nn import functional as F

IMGSZ = (64, 96)  # h, w: a 300 x 300 frame letterboxes to 64 x 64 with 16 px of grey on each side
NAMES = {0: "Apple", 1: "Mug", 2: "person"}
NM = 32
# frame squares (rows, cols) and what the boxes cover in frame pixels (input x 16..48 -> frame 0..150)
LEFT = (slice(60, 150), slice(30, 120))
RIGHT = (slice(150, 230), slice(180, 260))


def anchors(nc: int = 3, broken: bool = False) -> torch.Tensor:
    rows = []
    for cx, cy, w, h, cls, score in ((32, 32, 32, 64, 0, 0.9), (33, 32, 32, 64, 0, 0.8), (64, 32, 32, 64, 1, 0.85),
                                     (48, 32, 96, 64, 2, 0.95), (80, 10, 8, 8, 1, 0.1)):
        scores = [0.0] * nc
        scores[min(cls, nc - 1)] = score
        coeffs = [1.0] + [0.0] * (NM - 1)
        rows.append([cx, cy, w, h, *scores, *coeffs])
    a = torch.tensor(rows).T  # (4 + nc + 32, N)
    return a[:-1] if broken else a


class TinySeg(nn.Module):
    def __init__(self, nc: int = 3, broken: bool = False) -> None:
        super().__init__()
        self.register_buffer("anchors", anchors(nc, broken))

    def forward(self, x: torch.Tensor):
        red = F.avg_pool2d(x[:, :1] - x[:, 1:2], 4)  # (1, 1, H/4, W/4): 1 on red, 0 on grey
        protos = torch.cat([20 * (red - 0.5), torch.zeros_like(red).expand(-1, NM - 1, -1, -1)], 1)
        return self.anchors[None], protos


class TinySegEnd2End(TinySeg):
    """The NMS-free (end2end) layout: (1, max_det, 6 + nm) rows of x0, y0, x1, y1, score, class, coefficients."""

    def __init__(self) -> None:
        super().__init__()
        rows = [[16, 0, 48, 64, 0.9, 0], [48, 0, 80, 64, 0.85, 1], [0, 0, 96, 64, 0.95, 2], [76, 6, 84, 14, 0.1, 1]]
        self.anchors = torch.tensor([[*r, 1.0] + [0.0] * (NM - 1) for r in rows])


def export(path, module: nn.Module, metadata: dict | None) -> str:
    traced = torch.jit.trace(module.eval(), torch.zeros((1, 3, *IMGSZ)))
    extra = {"config.txt": json.dumps(metadata)} if metadata is not None else {}
    traced.save(str(path), _extra_files=extra)
    return str(path)


def meta(names=NAMES, **over) -> dict:
    # the keys ultralytics' exporter writes (json turns the int keys of names into strings)
    return {"description": "tiny test model", "stride": 32, "task": "segment", "batch": 1,
            "imgsz": list(IMGSZ), "names": {str(k): v for k, v in names.items()}, **over}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> str:
    return export(tmp_path_factory.mktemp("ckpt") / "tiny-seg.torchscript", TinySeg(), meta())


def scene() -> np.ndarray:
    rgb = np.full((300, 300, 3), 128, dtype=np.uint8)
    rgb[LEFT] = (255, 0, 0)
    rgb[RIGHT] = (255, 0, 0)
    return rgb


def square(where) -> np.ndarray:
    m = np.zeros((300, 300), dtype=bool)
    m[where] = True
    return m


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def request(rgb: np.ndarray, depth: np.ndarray | None = None) -> FrameRequest:
    return FrameRequest(rgb=g.encode_rgb(rgb), depth=None if depth is None else g.encode_depth(depth),
                        pose=g.Pose(x=0.0, z=0.0, horizon=30), step=0)


def test_letterbox_matches_ultralytics_padding():
    x, box = letterbox(scene(), IMGSZ)
    assert x.shape == (1, 3, 64, 96) and box.pad_x == 16 and box.pad_y == 0
    assert box.scale == pytest.approx(64 / 300)
    assert float(x[0, 0, 0, 0]) == pytest.approx(114 / 255)  # grey padding
    assert float(x[0, 0, 20, 16 + 15]) == pytest.approx(1.0) and float(x[0, 1, 20, 16 + 15]) == 0.0  # red square


def test_nms_keeps_the_best_of_overlapping_boxes():
    boxes = torch.tensor([[0, 0, 10, 10], [1, 0, 11, 10], [20, 20, 30, 30]], dtype=torch.float32)
    kept = nms(boxes, torch.tensor([0.5, 0.9, 0.7]), 0.5)
    assert kept.tolist() == [1, 2]
    assert float(box_iou(boxes[:1], boxes[1:2])) == pytest.approx(90 / 110)


def test_decode_gives_one_mask_per_object_cropped_to_its_box():
    x, box = letterbox(scene(), IMGSZ)
    preds, protos = TinySeg()(x)
    det = decode(preds, protos, box, (300, 300), conf=0.25, iou=0.7, max_det=100)
    assert sorted(det.classes.tolist()) == [0, 1, 2]  # the shifted Apple and the 0.1 Mug are gone
    by_class = {int(c): m.numpy() for c, m in zip(det.classes, det.masks, strict=True)}
    assert iou(by_class[0], square(LEFT)) > 0.85
    assert iou(by_class[1], square(RIGHT)) > 0.85
    assert not (by_class[0] & square(RIGHT)).any()  # the Apple box (frame x < 150) crops the right square
    assert iou(by_class[2], square(LEFT) | square(RIGHT)) > 0.85  # the whole-image box keeps both
    apple = det.boxes[det.classes == 0][0]
    assert apple.tolist() == pytest.approx([0.0, 0.0, 150.0, 300.0], abs=0.01)  # input x 16..48 -> frame 0..150


def test_an_end2end_export_is_decoded_without_nms(tmp_path):
    path = export(tmp_path / "e2e.torchscript", TinySegEnd2End(), meta(end2end=True))
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=path,
                                                                      ultralytics_depth="frame"))
    backend.warmup()
    assert backend.load_error is None, backend.load_error
    obs = backend.perceive(decode_frame(request(scene(), np.ones((300, 300), np.float32))))
    types = {t: obs.instance_ids == i for i, t in obs.instance_types.items()}
    assert set(types) == {"Apple", "Mug"}
    assert iou(types["Apple"], square(LEFT)) > 0.85 and iou(types["Mug"], square(RIGHT)) > 0.85
    # the same file read as the NMS layout does not fit: refused at start
    wrong = export(tmp_path / "e2e-unmarked.torchscript", TinySegEnd2End(), meta())
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=wrong))
    backend.warmup()
    assert backend.load_error is not None and backend.load_error.code == "invalid_checkpoint"


def test_backend_observation(tiny):
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=tiny,
                                                                      ultralytics_depth="frame"))
    backend.warmup()
    assert backend.load_error is None
    obs = backend.perceive(decode_frame(request(scene(), np.full((300, 300), 1.5, np.float32))))
    types = {t: obs.instance_ids == i for i, t in obs.instance_types.items()}
    assert set(types) == {"Apple", "Mug"}  # person has no ontology type
    assert iou(types["Apple"], square(LEFT)) > 0.85 and iou(types["Mug"], square(RIGHT)) > 0.85
    assert (obs.depth == 1.5).all()


def wait_ready(client: TestClient, timeout: float = 20.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        r = client.get("/readyz")
        body = r.json()
        if r.status_code == 200 or body["checks"].get("perception-startup") == "ok" or time.monotonic() > deadline:
            return r.status_code, body
        time.sleep(0.05)


def app_for(redis_url, **settings) -> TestClient:
    return TestClient(create_app(PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:",
                                                    map_size=200, backend="ultralytics", **settings)))


def test_the_service_maps_what_the_checkpoint_segments(redis_url, tiny):
    with app_for(redis_url, ultralytics_model=tiny) as client:
        status, body = wait_ready(client)
        assert status == 200, body
        assert client.post("/episodes/U/map", json={"targets": ["Apple", "Mug"]}).json()["backend"] == "ultralytics"
        depth = np.full((300, 300), 1.5, np.float32)
        r = client.post("/episodes/U/frames", json=request(scene(), depth).model_dump(mode="json"))
        assert r.status_code == 200, r.text
        out = r.json()
        objects = {o["object_type"]: o for o in out["objects"]}
        assert sorted(objects) == ["Apple", "Mug"] and len(out["objects"]) == 2  # NMS: one Apple
        assert objects["Apple"]["pixels"] == pytest.approx(90 * 90, rel=0.15)
        assert objects["Mug"]["pixels"] == pytest.approx(80 * 80, rel=0.15)
        assert objects["Apple"]["mapped"] and objects["Mug"]["mapped"]
        assert {"Apple", "Mug"} <= set(out["confirmed"])
        blobs = {o["object_type"] for o in client.get("/episodes/U/map").json()["objects"]}
        assert {"Apple", "Mug"} <= blobs


def test_a_missing_checkpoint_is_a_503_with_a_code(redis_url, tmp_path):
    with app_for(redis_url, ultralytics_model=str(tmp_path / "nope.torchscript")) as client:
        status, body = wait_ready(client)
        assert status == 503 and body["checks"]["model"].startswith("checkpoint_not_found:")
        client.post("/episodes/M/map", json={})
        r = client.post("/episodes/M/frames", json=request(scene()).model_dump(mode="json"))
        assert r.status_code == 503 and r.json()["error"]["code"] == "checkpoint_not_found"


def broken_checkpoints(tmp_path):
    garbage = tmp_path / "garbage.torchscript"
    garbage.write_bytes(b"not a zip file at all")
    onnx = tmp_path / "model.onnx"
    onnx.write_bytes(b"\x08\x07")
    return {
        "garbage": (str(garbage), "invalid_checkpoint"),
        "onnx": (str(onnx), "invalid_checkpoint"),
        "no metadata": (export(tmp_path / "bare.torchscript", TinySeg(), None), "invalid_checkpoint"),
        "detect task": (export(tmp_path / "det.torchscript", TinySeg(), meta(task="detect")), "invalid_checkpoint"),
        "wrong layout": (export(tmp_path / "bad.torchscript", TinySeg(broken=True), meta()), "invalid_checkpoint"),
        "names off by one": (export(tmp_path / "nc.torchscript", TinySeg(), meta(names={0: "Apple", 1: "Mug"})),
                             "invalid_checkpoint"),
        "class-agnostic": (export(tmp_path / "sam.torchscript", TinySeg(nc=1), meta(names={0: "object"})),
                           "labels_required"),
    }


def test_malformed_checkpoints_are_refused_at_start_with_a_code(tmp_path):
    for what, (path, code) in broken_checkpoints(tmp_path).items():
        backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=path))
        backend.warmup()
        assert backend.load_error is not None and backend.load_error.code == code, what
        assert backend.load_error.status == 503
        with pytest.raises(type(backend.load_error)):
            backend.perceive(decode_frame(request(scene())))


def test_a_label_map_names_a_class_agnostic_model(tmp_path):
    path = export(tmp_path / "sam.torchscript", TinySeg(nc=1), meta(names={0: "object"}))
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps({"object": "Apple"}))
    backend = build_backend("ultralytics", settings=PerceptionSettings(
        ultralytics_model=path, ultralytics_labels=str(labels), ultralytics_depth="frame"))
    backend.warmup()
    assert backend.load_error is None
    obs = backend.perceive(decode_frame(request(scene(), np.ones((300, 300), np.float32))))
    assert set(obs.instance_types.values()) == {"Apple"}
    labels.write_text(json.dumps({"object": "Unicorn"}))
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=path,
                                                                      ultralytics_labels=str(labels)))
    backend.warmup()
    assert backend.load_error.code == "invalid_label_map"


def test_depth_from_the_frame_only_refuses_a_frame_without_depth(tiny):
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=tiny,
                                                                      ultralytics_depth="frame"))
    backend.warmup()
    with pytest.raises(Exception) as info:
        backend.perceive(decode_frame(request(scene())))
    assert info.value.code == "missing_ground_truth" and info.value.status == 422


def test_without_frame_depth_the_learned_depth_net_measures(tiny):
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=tiny))
    backend.warmup()
    assert backend.load_error is None, backend.load_error
    obs = backend.perceive(decode_frame(request(scene())))
    assert obs.depth.shape == (300, 300) and (obs.depth > 0).all() and np.isfinite(obs.depth).all()
    assert set(obs.instance_types.values()) == {"Apple", "Mug"}
