"""scripts/compose-test's checks against a running stack (ROBOGPT_URL, the orchestrator).

  episode.py                      a real valid_seen episode through POST /episodes, to success
  episode.py --restart-midway CMD five of them, with CMD (`compose restart worker`) run while one runs
  episode.py --consumers N        N live consumers in the Redis group `workers` (ENGINE, PROJECT)
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import time

from robogpt_shared.clients import RoboGPT
from robogpt_shared.contracts.episode import EpisodeStatus

URL = os.environ.get("ROBOGPT_URL", "http://127.0.0.1:8000")
INSTRUCTION = "Put the soap bottle in the cabinet under the sink."
TRAJECTORY = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"


def client() -> RoboGPT:
    """The project's own client (the API token from ORCHESTRATOR_API_TOKEN, as it reads by default)."""
    return RoboGPT(URL, timeout=30)


def create(robo: RoboGPT) -> str:
    return robo.episodes.create(INSTRUCTION, trajectory=TRAJECTORY).episode_id


def say(msg: str) -> None:
    print(f"episode: {msg}", file=sys.stderr, flush=True)


def wait_all(robo: RoboGPT, eids: list[str], t0: float, timeout: float) -> list:
    done = []
    for eid in eids:
        try:
            got = robo.episodes.wait(eid, timeout=max(0.1, timeout - (time.monotonic() - t0)), poll=0.5)
        except TimeoutError as exc:
            raise SystemExit(f"{exc} ({timeout:.0f} s in all)") from None
        if got.status is not EpisodeStatus.SUCCEEDED:
            raise SystemExit(f"episode {eid} {got.status.value}: {got.failure}")
        m = got.metrics
        assert m.success and m.goal_conditions_met == m.goal_conditions_total > 0, m
        done.append(got)
    return done


def run_episode(timeout: float) -> None:
    t0 = time.monotonic()
    with client() as robo:
        eid = create(robo)
        say(f"{eid} created")
        got = wait_all(robo, [eid], t0, timeout)[0]
    m = got.metrics
    say(f"{eid} succeeded: {m.steps} steps, goal conditions {m.goal_conditions_met}/{m.goal_conditions_total}, "
        f"{time.monotonic() - t0:.1f} s")


def restart_midway(restart: str, timeout: float, n: int = 5) -> None:
    """n episodes queued for one worker (an episode takes about a second: n of them keep it busy
    while `restart` starts), `restart` run once one of them is past its first steps, then all n
    must succeed."""
    t0 = time.monotonic()
    with client() as robo:
        eids = [create(robo) for _ in range(n)]
        while not any((got := robo.episodes.get(e)).status is EpisodeStatus.RUNNING and got.steps_taken >= 2
                      for e in eids):
            if time.monotonic() - t0 > timeout:
                raise SystemExit("no episode started running")
            time.sleep(0.1)
        say(f"{got.episode_id} running at step {got.steps_taken}: {restart}")
        subprocess.run(shlex.split(restart), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        restarted = time.monotonic()
        wait_all(robo, eids, t0, timeout)
    say(f"all {n} episodes succeeded, {time.monotonic() - restarted:.1f} s after the restart")


def consumers(want: int, timeout: float) -> None:
    """`want` worker containers each take an episode: 2 x want episodes posted at once, and after
    them the group `workers` has a consumer of each container (its hostname is the container's id)."""
    engine, project = os.environ.get("ENGINE", "podman"), os.environ.get("PROJECT", "robogpt")

    def ps(service: str, fmt: str) -> list[str]:
        return subprocess.run(
            [engine, "ps", "--filter", f"label=com.docker.compose.project={project}",
             "--filter", f"label=com.docker.compose.service={service}", "--format", fmt, "--no-trunc"],
            check=True, capture_output=True, text=True).stdout.split()

    workers = {cid[:12] for cid in ps("worker", "{{.ID}}")}
    assert len(workers) == want, f"{len(workers)} worker containers, want {want}"
    t0 = time.monotonic()
    with client() as robo:
        eids = [create(robo) for _ in range(2 * want)]
        wait_all(robo, eids, t0, timeout)
    out = subprocess.run([engine, "exec", ps("redis", "{{.Names}}")[0], "redis-cli", "XINFO", "CONSUMERS",
                          "robogpt:episodes:queue", "workers"], check=True, capture_output=True, text=True).stdout.split()
    names = [out[i + 1] for i in range(len(out) - 1) if out[i] == "name"]
    seen = {n.split("-", 1)[0] for n in names} & workers
    if seen != workers:
        raise SystemExit(f"consumers {names}: none from worker containers {sorted(workers - seen)}")
    say(f"{2 * want} episodes succeeded in {time.monotonic() - t0:.1f} s; the group's consumers include one per "
        f"worker container: {', '.join(sorted(n for n in names if n.split('-', 1)[0] in workers))}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--restart-midway", metavar="CMD")
    ap.add_argument("--consumers", type=int)
    ap.add_argument("--timeout", type=float, default=300)
    args = ap.parse_args()
    if args.consumers:
        consumers(args.consumers, args.timeout)
    elif args.restart_midway:
        restart_midway(args.restart_midway, args.timeout)
    else:
        run_episode(args.timeout)


if __name__ == "__main__":
    main()
