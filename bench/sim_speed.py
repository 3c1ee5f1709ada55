"""Simulator speed: steps/s in process (symbolic and rendered), over real HTTP, and ms per frame.

    .venv/bin/python bench/sim_speed.py [--trajectories 40] [--frames-only]

Workload: the expert low-level actions of the first N shipped valid_seen trajectories, replayed
(a realistic mix of moves, turns and interactions). One process, numpy limited to one thread.
Aims (issue 3): >= 200 symbolic steps/s in process, <= 15 ms per rendered 300x300 frame
(RGB + depth + segmentation); issue 22: the same with the textured appearance, printed beside the
flat colours with the ratio.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time

import httpx

from robogpt_cli.launcher import start_service
from robogpt_shared.contracts.simulator import ResetRequest
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_shared.alfred import load_split
from robogpt_simulator.appearance import FLAT, Appearance, appearance_seed
from robogpt_simulator.render import render_frames
from robogpt_simulator.replay import to_action


def in_process(trajs: list[tuple[str, dict]], render: bool) -> tuple[int, float]:
    sim = BuiltinSimulator(render=render)
    steps, elapsed = 0, 0.0
    for _, traj in trajs:
        sim.reset(options=ResetRequest(traj_data=traj, render=render))
        actions = [to_action(a["api_action"]) for a in traj["plan"]["low_actions"]]
        t0 = time.perf_counter()
        for a in actions:
            steps += 1
            if sim.step(a).truncated:
                break
        elapsed += time.perf_counter() - t0
    return steps, elapsed


def frame_times(trajs: list[tuple[str, dict]]) -> dict[str, tuple[float, float]]:
    """Mean wall and CPU ms per render_frames call (arrays only) over every pose the experts pass
    through, flat colours and the textured appearance side by side: both render each pose in turn,
    so a change of load on a shared machine falls on both alike. Trajectory k is textured with the
    evaluation appearance seed appearance_seed("eval", k). CPU time (process_time) is what one core
    spends; wall time also counts waiting for a core on a shared machine."""
    sim = BuiltinSimulator(render=False)
    wall = {"flat": 0.0, "textured": 0.0}
    cpu = dict(wall)
    n = 0
    for k, (_, traj) in enumerate(trajs):
        sim.reset(options=ResetRequest(traj_data=traj, render=False))
        looks = {"flat": FLAT, "textured": Appearance.textured(appearance_seed("eval", k))}
        for a in traj["plan"]["low_actions"]:
            if sim.step(to_action(a["api_action"])).truncated:
                break
            for name, look in looks.items():
                t0, c0 = time.perf_counter(), time.process_time()
                render_frames(sim.episode.world, appearance=look)
                wall[name] += time.perf_counter() - t0
                cpu[name] += time.process_time() - c0
            n += 1
    return {name: (wall[name] / n * 1000, cpu[name] / n * 1000, n) for name in wall}


def over_http(trajs: list[tuple[str, dict]], render: bool) -> tuple[int, float]:
    proc, base = start_service("simulator", timeout=60)
    try:
        with httpx.Client(base_url=base, timeout=30) as c:
            steps, elapsed = 0, 0.0
            for traj_id, traj in trajs:
                ep = c.post("/episodes", json={"trajectory_id": traj_id, "render": render}).json()
                url = f"/episodes/{ep['episode_id']}/step"
                actions = [to_action(a["api_action"]).model_dump(exclude_none=True) for a in traj["plan"]["low_actions"]]
                t0 = time.perf_counter()
                for a in actions:
                    steps += 1
                    r = c.post(url, json={"action": a})
                    r.raise_for_status()
                    if r.json()["truncated"]:
                        break
                elapsed += time.perf_counter() - t0
            return steps, elapsed
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trajectories", type=int, default=40)
    parser.add_argument("--frames-only", action="store_true", help="stop after the per-frame render times")
    args = parser.parse_args()
    trajs = list(load_split("valid_seen").items())[: args.trajectories]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"workload: expert actions of {len(trajs)} valid_seen trajectories; 1 numpy thread; "
          f"{os.cpu_count()} cores, load average {load:.1f}")
    if not args.frames_only:
        s, t = in_process(trajs, render=False)
        print(f"in process, symbolic : {s / t:8.1f} steps/s  ({s} steps, {t:.2f} s)  aim >= 200 -> x{s / t / 200:.1f}")
        s, t = in_process(trajs[:10], render=True)
        print(f"in process, rendered : {s / t:8.1f} steps/s  (RGB PNG + depth + 16-bit seg PNG, base64, "
              "in the Observation)")
    times = frame_times(trajs[:10])
    for name, (ms, cpu_ms, n) in times.items():
        print(f"render 300x300 frame, {name:8s}: {ms:6.2f} ms wall, {cpu_ms:5.2f} ms CPU per frame (RGB + depth + "
              f"segmentation arrays, {n} frames)  aim <= 15 ms -> x{15 / cpu_ms:.1f} (CPU), x{15 / ms:.1f} (wall)")
    (flat_ms, flat_cpu, _), (tex_ms, tex_cpu, _) = times["flat"], times["textured"]
    print(f"textured / flat      : x{tex_cpu / flat_cpu:.2f} CPU, x{tex_ms / flat_ms:.2f} wall")
    if args.frames_only:
        return
    s, t = over_http(trajs[:10], render=False)
    print(f"HTTP (uvicorn), symbolic: {s / t:6.1f} steps/s")
    s, t = over_http(trajs[:5], render=True)
    print(f"HTTP (uvicorn), rendered: {s / t:6.1f} steps/s")


if __name__ == "__main__":
    main()
