"""Perception map update speed: ms per 300 x 300 frame with the `gt` backend, on one thread.

Frames are ray-cast from a synthetic room (walls, furniture, small objects; robogpt_perception.
synthetic) at 24 poses, then applied in turn to one map with every large ALFRED type as a channel
plus a goal family (C = 58). Printed: the map update alone (the issue's target: <= 20 ms), then
the other per-frame work of POST /frames: decoding the frame's PNG/float32 payloads and the
Redis state codec (zstd + packbits, both ways). With the `learned` extra installed it also times
the learned backend (both networks, RGB -> classes + depth at 300 x 300; target <= 150 ms) and the
ultralytics backend's own pre- and post-processing (letterbox, NMS, masks) for the outputs of a
640 x 640, 80-class YOLO-seg model (8400 anchors, 40 of them above conf; the model's own forward pass
depends on the checkpoint and is not timed here).

    python bench/perception_map.py [--frames 24] [--repeat 5] [--no-learned]
"""

from __future__ import annotations

import argparse
import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import statistics
import time

import cv2
import numpy as np
from robogpt_perception.channels import choose_channels
from robogpt_perception.frames import decode_frame
from robogpt_perception.semantic_map import MapParams, Observation, SemanticMap
from robogpt_perception.store import decode_grid, encode_grid
from robogpt_perception.synthetic import Box, frame_payload, render
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import FrameRequest

TARGET_MS = 20.0
LEARNED_TARGET_MS = 150.0


def room() -> list[Box]:
    walls = [
        Box(10, "Wall", (-3.0, 0.0, -3.1), (3.0, 2.6, -3.0)), Box(11, "Wall", (-3.0, 0.0, 3.0), (3.0, 2.6, 3.1)),
        Box(12, "Wall", (-3.1, 0.0, -3.0), (-3.0, 2.6, 3.0)), Box(13, "Wall", (3.0, 0.0, -3.0), (3.1, 2.6, 3.0)),
    ]
    things = [
        Box(20, "Fridge", (2.2, 0.0, 2.0), (2.9, 1.8, 2.9)), Box(21, "CounterTop", (-2.9, 0.0, 1.0), (-2.2, 0.9, 2.9)),
        Box(22, "DiningTable", (-0.8, 0.0, -0.6), (0.8, 0.75, 0.6)), Box(23, "Cabinet", (-2.9, 1.5, 1.0), (-2.5, 2.2, 2.9)),
        Box(24, "Microwave", (-2.8, 0.9, 2.2), (-2.4, 1.2, 2.7)), Box(25, "GarbageCan", (2.5, 0.0, -2.9), (2.9, 0.5, -2.5)),
        Box(26, "Chair", (-0.3, 0.0, 0.8), (0.3, 0.9, 1.3)), Box(27, "Sink", (-2.9, 0.8, 0.2), (-2.3, 0.9, 0.9)),
        Box(30, "WineBottle", (0.1, 0.75, 0.0), (0.2, 1.05, 0.1)), Box(31, "Glassbottle", (-0.5, 0.75, 0.2), (-0.4, 0.95, 0.3)),
        Box(32, "Apple", (0.4, 0.75, -0.3), (0.5, 0.85, -0.2)), Box(33, "SoapBottle", (-2.7, 0.9, 0.1), (-2.6, 1.1, 0.2)),
    ]
    return walls + things


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-learned", action="store_true", help="skip timing the learned backend")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    boxes = room()
    rng = np.random.default_rng(0)
    poses = [g.Pose(x=float(rng.uniform(-1.8, 1.8)), z=float(rng.uniform(-2.0, -1.0) if i % 2 else rng.uniform(1.5, 2.0)),
                    rotation=float(90 * (i % 4)), horizon=float(rng.choice([0, 15, 30, 45])))
             for i in range(args.frames)]
    types = {b.instance: b.object_type for b in boxes if b.object_type != "Wall"}
    observations = []
    for pose in poses:
        depth, ids = render(pose, boxes)
        observations.append(Observation(depth=depth, instance_ids=ids, instance_types=types))
    channels = choose_channels(["Glassbottle"], ["WineBottle"], None)
    smap = SemanticMap(channels, MapParams(), (0.0, 0.0))
    for obs, pose in zip(observations, poses, strict=True):  # warm-up pass fills the map
        smap.integrate(obs, pose)
    update_ms = []
    for _ in range(args.repeat):
        for obs, pose in zip(observations, poses, strict=True):
            t = time.perf_counter()
            smap.integrate(obs, pose)
            update_ms.append((time.perf_counter() - t) * 1000)
    requests = [FrameRequest.model_validate(frame_payload(p, boxes, i)) for i, p in enumerate(poses[:8])]
    decode_ms = []
    for req in requests * 2:
        t = time.perf_counter()
        decode_frame(req)
        decode_ms.append((time.perf_counter() - t) * 1000)
    codec_ms = []
    for _ in range(20):
        t = time.perf_counter()
        decode_grid(encode_grid(smap.grid), smap.grid.shape)
        codec_ms.append((time.perf_counter() - t) * 1000)

    def line(name: str, values: list[float], target: float | None = None) -> str:
        med, p95 = statistics.median(values), float(np.percentile(values, 95))
        text = f"{name:<34} median {med:6.2f} ms   p95 {p95:6.2f} ms"
        if target is not None:
            text += f"   target <= {target:.0f} ms   ratio {med / target:.2f}"
        return text

    print(f"perception map, gt backend, one thread: {len(update_ms)} updates of 300x300 frames, "
          f"map {smap.params.size}x{smap.params.size} x {len(channels)} channels")
    print(line("map update (integrate)", update_ms, TARGET_MS))
    print(line("frame decode (PNG + float32)", decode_ms))
    print(line("state codec (zstd packbits, r+w)", codec_ms))
    print(line("per-frame total (sum of medians)", [statistics.median(update_ms) + statistics.median(decode_ms)
                                                    + statistics.median(codec_ms)]))
    if not args.no_learned:
        learned_ms = time_learned(requests)
        if learned_ms:
            print(line("learned inference (seg + depth)", learned_ms, LEARNED_TARGET_MS))
        decode_ms = time_yolo_decode()
        if decode_ms:
            print(line("ultralytics pre/post-processing", decode_ms))


def time_learned(requests: list[FrameRequest]) -> list[float] | None:
    try:
        from robogpt_perception.backends.learned import LearnedBackend
    except ImportError:
        print("learned backend: torch not installed (pip install robogpt-perception[learned])")
        return None
    backend = LearnedBackend(threads=1)
    backend.warmup()
    frames = [decode_frame(r) for r in requests]
    backend.perceive(frames[0])
    out = []
    for frame in frames * 3:
        t = time.perf_counter()
        backend.perceive(frame)
        out.append((time.perf_counter() - t) * 1000)
    return out


def time_yolo_decode() -> list[float] | None:
    try:
        import torch
        from robogpt_perception.backends.yolo_decode import decode, letterbox
    except ImportError:
        return None
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(0)
    nc, nm, n = 80, 32, 8400
    preds = torch.zeros((1, 4 + nc + nm, n))
    preds[0, :2] = torch.rand((2, n), generator=gen) * 640
    preds[0, 2:4] = 20 + torch.rand((2, n), generator=gen) * 200
    preds[0, 4 + torch.randint(0, nc, (40,), generator=gen), torch.randint(0, n, (40,), generator=gen)] = 0.9
    preds[0, 4 + nc:] = torch.randn((nm, n), generator=gen)
    protos = torch.randn((1, nm, 160, 160), generator=gen)
    rgb = np.zeros((300, 300, 3), dtype=np.uint8)
    out = []
    for _ in range(20):
        t = time.perf_counter()
        _, box = letterbox(rgb, (640, 640))
        decode(preds, protos, box, (300, 300), conf=0.25, iou=0.7, max_det=100)
        out.append((time.perf_counter() - t) * 1000)
    return out


if __name__ == "__main__":
    main()
