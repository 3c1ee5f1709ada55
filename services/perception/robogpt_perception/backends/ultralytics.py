"""The `ultralytics` backend: a user-given ultralytics segmentation checkpoint (YOLOv8-seg, YOLO11-seg,
FastSAM) exported to TorchScript or ONNX, run with torch or onnxruntime alone (ultralytics is not
imported; yolo_decode does its pre- and post-processing).

The checkpoint is `model.export(format="torchscript")`'s *.torchscript file, whose `config.txt`
extra file carries ultralytics' metadata (`names`, `imgsz`, `stride`, `task`), or
`model.export(format="onnx")`'s *.onnx file, which carries the same keys in its metadata_props. Class names become
ontology types by `robogpt_shared.ontology.canonical_type` ("dining table" -> DiningTable), or by a
label map (PERCEPTION_ULTRALYTICS_LABELS, JSON `{class name or index: ontology type or null}`,
null drops the class); classes that map to no type are dropped (COCO's "person"). A checkpoint
none of whose classes maps (class-agnostic FastSAM: one class "object") is refused with
`labels_required`: no offline labeller (CLIP) ships here.

Depth (PERCEPTION_ULTRALYTICS_DEPTH): `frame` takes the frame's depth (422 `missing_ground_truth`
without one), `learned` the learned backend's depth net, `auto` (default) the frame's when it has
one, else the net's.

A missing or unusable checkpoint does not stop the service: `/readyz` stays 503 with
`model: <code>: <message>` and every frame gets that error (503, codes in robogpt_perception.errors).
"""

from __future__ import annotations

import ast
import json
import threading
from pathlib import Path
from typing import Literal

import numpy as np
from robogpt_shared.contracts.perception import MissingGroundTruth, ModelNotLoaded
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.ontology.model import canonical_type

from robogpt_perception.backends import PerceptionBackend
from robogpt_perception.errors import CheckpointNotFound, InvalidCheckpoint, InvalidLabelMap, LabelsRequired
from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation
from robogpt_perception.settings import PerceptionSettings

DepthSource = Literal["auto", "frame", "learned"]


def read_metadata(extra: str) -> dict:
    """A TorchScript export's metadata: its config.txt extra file, a JSON object."""
    try:
        meta = json.loads(extra)
    except json.JSONDecodeError as exc:
        raise InvalidCheckpoint("the checkpoint's config.txt is not JSON", detail={"error": str(exc)}) from exc
    if not isinstance(meta, dict):
        raise InvalidCheckpoint("the checkpoint's config.txt is not a JSON object")
    return check_metadata(meta)


def read_onnx_metadata(props: dict[str, str]) -> dict:
    """An ONNX export's metadata: ultralytics writes each key as the str() of a Python value into the
    model's metadata_props ("names": "{0: 'person', ...}", "imgsz": "[640, 640]")."""
    meta: dict = {}
    for key, text in props.items():
        try:
            meta[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            meta[key] = text  # a plain string ("segment", a date, a licence)
    return check_metadata(meta)


def check_metadata(meta: dict) -> dict:
    names = meta.get("names")
    if isinstance(names, list):
        names = dict(enumerate(names))
    if not isinstance(names, dict) or not names:
        raise InvalidCheckpoint("the checkpoint's metadata has no class names", detail={"keys": sorted(meta)})
    try:
        names = {int(k): str(v) for k, v in names.items()}
    except (TypeError, ValueError) as exc:
        raise InvalidCheckpoint("class names must be keyed by index") from exc
    if sorted(names) != list(range(len(names))):
        raise InvalidCheckpoint("class indices must be 0..nc-1", detail={"indices": sorted(names)[:20]})
    imgsz = meta.get("imgsz")
    if isinstance(imgsz, int):
        imgsz = [imgsz, imgsz]
    if not (isinstance(imgsz, list) and len(imgsz) == 2 and all(isinstance(v, int) and 32 <= v <= 4096 for v in imgsz)):
        raise InvalidCheckpoint("the checkpoint's metadata needs imgsz [h, w] (32..4096)", detail={"imgsz": imgsz})
    task = meta.get("task", "segment")
    if task != "segment":
        raise InvalidCheckpoint(f"the checkpoint is a {task!r} model; the map needs masks (a segment model)",
                                detail={"task": task})
    return {"names": names, "imgsz": (imgsz[0], imgsz[1]), "stride": meta.get("stride"),
            "end2end": bool(meta.get("end2end", False))}


def class_types(names: dict[int, str], label_map: dict[str, str | None] | None) -> dict[int, str]:
    """Class index -> ontology type, for the classes that have one."""
    out: dict[int, str] = {}
    for i, name in names.items():
        if label_map is not None and (str(i) in label_map or name in label_map):
            target = label_map[str(i)] if str(i) in label_map else label_map[name]
            if target is None:
                continue
            typ = canonical_type(target)
            if typ is None:
                raise InvalidLabelMap(f"label map: {target!r} (for class {name!r}) is no ontology type",
                                      detail={"class": name, "type": target})
            out[i] = typ
        elif (typ := canonical_type(name)) is not None:
            out[i] = typ
    if not out:
        raise LabelsRequired(
            "no class of the checkpoint names an ontology type (a class-agnostic model such as FastSAM?): "
            "give PERCEPTION_ULTRALYTICS_LABELS, a JSON map from class name to ontology type",
            detail={"classes": [names[i] for i in sorted(names)][:20]},
        )
    return out


def read_label_map(path: str) -> dict[str, str | None]:
    try:
        raw = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InvalidLabelMap(f"cannot read the label map {path!r}", detail={"error": str(exc)}) from exc
    if not isinstance(raw, dict) or not all(isinstance(v, str | None) for v in raw.values()):
        raise InvalidLabelMap("the label map must be a JSON object of class name -> ontology type (or null)")
    return {str(k): v for k, v in raw.items()}


class UltralyticsBackend(PerceptionBackend):
    name = "ultralytics"

    def __init__(self, model_path: str | None, *, labels_path: str | None = None, conf: float = 0.25,
                 iou: float = 0.7, max_det: int = 100, depth: DepthSource = "auto",
                 weights_dir: Path | None = None, threads: int = 1) -> None:
        self.model_path = model_path
        self.labels_path = labels_path
        self.conf, self.iou, self.max_det = conf, iou, max_det
        self.depth_source = depth
        self.weights_dir = weights_dir
        self.threads = threads
        self.load_error: ServiceError | None = None
        self._model = None
        self._depth_net = None
        self._lock = threading.Lock()

    # --- loading --------------------------------------------------------------------------------
    def warmup(self) -> None:
        """Load and check the checkpoint; a failure is kept (readiness and frames report it)."""
        try:
            self._load()
        except ServiceError as exc:
            self.load_error = exc
        except Exception as exc:  # anything else (torch missing, a broken install) is reported the same way
            self.load_error = InvalidCheckpoint(f"loading the checkpoint failed: {exc!r}"[:500])

    def _load(self) -> None:
        import torch

        torch.set_num_threads(self.threads)
        if not self.model_path:
            raise CheckpointNotFound("the ultralytics backend needs PERCEPTION_ULTRALYTICS_MODEL "
                                     "(a *.torchscript or *.onnx file)")
        path = Path(self.model_path)
        if not path.is_file():
            raise CheckpointNotFound(f"no checkpoint at {self.model_path!r}", detail={"path": self.model_path})
        model, meta = _load_onnx(path, self.threads) if path.suffix == ".onnx" else _load_torchscript(path)
        label_map = read_label_map(self.labels_path) if self.labels_path else None
        self.names, self.imgsz, self.end2end = meta["names"], meta["imgsz"], meta["end2end"]
        self.types = class_types(self.names, label_map)
        self._model = model
        self._run(torch.zeros((1, 3, *self.imgsz)))  # checks the output layout
        if self.depth_source != "frame":
            from robogpt_perception.learned.model import load

            try:
                _, self._depth_net, _ = load(self.weights_dir)
            except (OSError, ValueError) as exc:
                raise InvalidCheckpoint("the learned depth net (PERCEPTION_ULTRALYTICS_DEPTH != frame) did not load",
                                        detail={"error": str(exc)}) from exc

    def _run(self, x):
        import torch

        with torch.inference_mode():
            try:
                out = self._model(x)
            except Exception as exc:
                raise InvalidCheckpoint("the checkpoint failed on an input of its imgsz",
                                        detail={"imgsz": list(self.imgsz), "error": str(exc)[:300]}) from exc
        # export mode returns (preds, protos); training-style heads return (preds, (feats, coeffs, protos))
        if isinstance(out, list | tuple) and len(out) == 2 and isinstance(out[1], list | tuple):
            out = (out[0], out[1][-1])
        if not (isinstance(out, list | tuple) and len(out) == 2 and all(isinstance(t, torch.Tensor) for t in out)):
            raise InvalidCheckpoint("a segmentation checkpoint returns (preds, protos)",
                                    detail={"got": type(out).__name__})
        preds, protos = out
        nc = len(self.names)
        shape_ok = preds.ndim == 3 and protos.ndim == 4 and preds.shape[0] == protos.shape[0] == 1
        if self.end2end:
            shape_ok = shape_ok and preds.shape[2] == 6 + protos.shape[1]
            layout = "preds (1, max_det, 6 + nm) (end2end)"
        else:
            shape_ok = shape_ok and preds.shape[1] == 4 + nc + protos.shape[1]
            layout = f"preds (1, 4 + {nc} + nm, N)"
        if not shape_ok:
            raise InvalidCheckpoint(
                f"outputs do not fit ultralytics' layout: {layout}, protos (1, nm, h, w)",
                detail={"preds": list(preds.shape), "protos": list(protos.shape), "classes": nc},
            )
        return preds, protos

    # --- frames ---------------------------------------------------------------------------------
    def perceive(self, frame: Frame) -> Observation:
        if self.load_error is not None:
            raise self.load_error
        if self._model is None:
            raise ModelNotLoaded("the ultralytics checkpoint is still loading")
        if self.depth_source == "frame" and frame.depth is None:
            raise MissingGroundTruth("PERCEPTION_ULTRALYTICS_DEPTH=frame needs the frame's depth",
                                     detail={"missing": ["depth"]})
        from robogpt_perception.backends.yolo_decode import decode, letterbox

        h, w = frame.rgb.shape[:2]
        with self._lock:
            x, box = letterbox(frame.rgb, self.imgsz)
            preds, protos = self._run(x)
            det = decode(preds, protos, box, (h, w), conf=self.conf, iou=self.iou, max_det=self.max_det,
                         end2end=self.end2end)
            depth = frame.depth if frame.depth is not None else self._predict_depth(frame)
        ids = np.zeros((h, w), dtype=np.int32)
        types: dict[int, str] = {}
        masks = det.masks.numpy()
        order = np.argsort(det.scores.numpy(), kind="stable")  # ascending: the most confident paints last
        n = 0
        for k in order:
            typ = self.types.get(int(det.classes[k]))
            if typ is None or not masks[k].any():
                continue
            n += 1
            ids[masks[k]] = n
            types[n] = typ
        present = set(np.unique(ids).tolist())
        return Observation(depth=depth.astype(np.float32), instance_ids=ids,
                           instance_types={i: t for i, t in types.items() if i in present}, camera=frame.camera)

    def _predict_depth(self, frame: Frame) -> np.ndarray:
        import torch

        from robogpt_perception.learned.model import predict_depth

        with torch.inference_mode():
            rgb = torch.from_numpy(np.ascontiguousarray(frame.rgb))[None]
            return predict_depth(self._depth_net, rgb, frame.rgb.shape[:2], [frame.pose.horizon],
                                 [frame.pose.camera_height])[0].numpy()


def _load_torchscript(path: Path):
    """`model.export(format="torchscript")`: the module, run in its own dtype, and config.txt's metadata."""
    import torch

    extra = {"config.txt": ""}
    try:
        module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra).eval()
    except Exception as exc:  # torch raises RuntimeError or others on a file that is not TorchScript
        raise InvalidCheckpoint(f"{str(path)!r} is not a TorchScript file",
                                detail={"path": str(path), "error": str(exc)[:300]}) from exc
    if not extra["config.txt"]:
        raise InvalidCheckpoint("the checkpoint has no ultralytics metadata (config.txt extra file)",
                                detail={"path": str(path)})
    text = extra["config.txt"]
    meta = read_metadata(text.decode() if isinstance(text, bytes) else text)
    try:
        dtype = next(module.parameters()).dtype
    except StopIteration:
        dtype = torch.float32
    return (lambda x: module(x.to(dtype))), meta


def _load_onnx(path: Path, threads: int):
    """`model.export(format="onnx")`, run by onnxruntime on the CPU: its outputs as torch tensors."""
    import torch

    try:
        import onnxruntime as ort
    except ImportError as exc:
        raise InvalidCheckpoint("an ONNX checkpoint needs onnxruntime: pip install 'robogpt-perception[ultralytics]'",
                                detail={"path": str(path)}) from exc
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = threads
    try:
        session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own errors on a file that is not an ONNX model
        raise InvalidCheckpoint(f"{str(path)!r} is not an ONNX model",
                                detail={"path": str(path), "error": str(exc)[:300]}) from exc
    props = session.get_modelmeta().custom_metadata_map
    if not props:
        raise InvalidCheckpoint("the checkpoint has no ultralytics metadata (the ONNX model's metadata_props)",
                                detail={"path": str(path)})
    meta = read_onnx_metadata(props)
    feed = session.get_inputs()[0]
    half = feed.type == "tensor(float16)"

    def run(x):
        x = x.numpy().astype(np.float16 if half else np.float32)
        return tuple(torch.from_numpy(np.asarray(o, dtype=np.float32)) for o in session.run(None, {feed.name: x}))

    return run, meta


def create(*, weights_dir: Path | None = None, threads: int = 1,
           settings: PerceptionSettings | None = None) -> UltralyticsBackend:
    """The registry's factory (backends.PERCEPTION_BACKENDS): the checkpoint and its options from the settings."""
    s = settings or PerceptionSettings()
    return UltralyticsBackend(s.ultralytics_model, labels_path=s.ultralytics_labels, conf=s.ultralytics_conf,
                              iou=s.ultralytics_iou, max_det=s.ultralytics_max_det, depth=s.ultralytics_depth,
                              weights_dir=weights_dir, threads=threads)
