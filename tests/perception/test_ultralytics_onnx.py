"""The `ultralytics` backend on an ONNX export: test_ultralytics's tiny model exported with
torch.onnx, its metadata in the model's metadata_props as ultralytics' ONNX exporter writes them
(each value the str() of a Python value). It must see what the TorchScript export sees."""

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the ultralytics backend needs torch")
onnx = pytest.importorskip("onnx", reason="building the test model needs onnx (cli[test])")
pytest.importorskip("onnxruntime", reason="ONNX checkpoints need onnxruntime (perception[ultralytics])")

from robogpt_perception.backends import build_backend
from robogpt_perception.backends.ultralytics import read_onnx_metadata
from robogpt_perception.frames import decode_frame
from robogpt_perception.settings import PerceptionSettings

from tests.perception.test_ultralytics import IMGSZ, LEFT, NAMES, RIGHT, TinySeg, export, iou, meta, request, scene, square


def export_onnx(path, module, metadata: dict | None) -> str:
    torch.onnx.export(module.eval(), torch.zeros((1, 3, *IMGSZ)), str(path), dynamo=False,
                      input_names=["images"], output_names=["output0", "output1"])
    if metadata is not None:
        model = onnx.load(str(path))
        for key, value in metadata.items():
            prop = model.metadata_props.add()
            prop.key, prop.value = key, str(value)
        onnx.save(model, str(path))
    return str(path)


def onnx_meta(**over) -> dict:
    """ultralytics' ONNX metadata: names keyed by int, imgsz a list, all later written as str()."""
    return {**meta(**over), "names": dict(NAMES) if "names" not in over else over["names"]}


def observe(path: str):
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=path,
                                                                      ultralytics_depth="frame"))
    backend.warmup()
    assert backend.load_error is None, backend.load_error
    return backend.perceive(decode_frame(request(scene(), np.full((300, 300), 1.5, np.float32))))


def test_metadata_props_are_read_as_python_values():
    got = read_onnx_metadata({"names": "{0: 'Apple', 1: 'Mug'}", "imgsz": "[64, 96]", "task": "segment",
                              "stride": "32", "description": "Ultralytics YOLO11n-seg", "end2end": "False"})
    assert got["names"] == {0: "Apple", 1: "Mug"} and got["imgsz"] == (64, 96) and got["end2end"] is False


def test_an_onnx_export_sees_what_the_torchscript_export_sees(tmp_path):
    obs = observe(export_onnx(tmp_path / "tiny-seg.onnx", TinySeg(), onnx_meta()))
    types = {t: obs.instance_ids == i for i, t in obs.instance_types.items()}
    assert set(types) == {"Apple", "Mug"}  # person has no ontology type
    assert iou(types["Apple"], square(LEFT)) > 0.85 and iou(types["Mug"], square(RIGHT)) > 0.85
    ts = observe(export(tmp_path / "tiny-seg.torchscript", TinySeg(), meta()))
    for typ in ("Apple", "Mug"):
        mine = obs.instance_ids == next(i for i, t in obs.instance_types.items() if t == typ)
        theirs = ts.instance_ids == next(i for i, t in ts.instance_types.items() if t == typ)
        assert (mine == theirs).all(), typ


@pytest.mark.parametrize(("what", "code"), [("no metadata", "invalid_checkpoint"),
                                             ("detect task", "invalid_checkpoint"),
                                             ("class-agnostic", "labels_required")])
def test_malformed_onnx_checkpoints_are_refused_with_a_code(tmp_path, what, code):
    module, metadata = {"no metadata": (TinySeg(), None),
                        "detect task": (TinySeg(), onnx_meta(task="detect")),
                        "class-agnostic": (TinySeg(nc=1), onnx_meta(names={0: "object"}))}[what]
    path = export_onnx(tmp_path / "bad.onnx", module, metadata)
    backend = build_backend("ultralytics", settings=PerceptionSettings(ultralytics_model=path))
    backend.warmup()
    assert backend.load_error is not None and backend.load_error.code == code and backend.load_error.status == 503
