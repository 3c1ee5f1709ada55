"""scripts/compose-test's checks against a running stack (ROBOGPT_URL, the orchestrator).

  episode.py                      a real valid_seen episode through POST /episodes, to success
  episode.py --restart-midway KILL START  five of them, the worker killed (KILL) while one runs and
                                  started again (START): all succeed, and those cut off ran again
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


def _run(cmd: str) -> None:
    subprocess.run(shlex.split(cmd), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def restart_midway(kill: str, start: str, timeout: float, n: int = 5, tries: int = 3) -> None:
    """The worker restarted midway, as `compose restart -t 0 worker` does it, in its two halves:
    n episodes queued for one worker, `kill` run once one of them is past its first steps, then the
    episodes still running are noted (nothing runs them while the worker is down: they are cut off
    midway), then `start`. All n must succeed, and each one cut off must have run again (its attempt,
    the worker's fencing token, went up). An episode takes about two seconds, so the kill may come
    after the last step: then the exercise is repeated, up to `tries` times."""
    with client() as robo:
        for _ in range(tries):
            t0 = time.monotonic()
            eids = [create(robo) for _ in range(n)]
            while not any((got := robo.episodes.get(e)).status is EpisodeStatus.RUNNING and got.steps_taken >= 2
                          for e in eids):
                if time.monotonic() - t0 > timeout:
                    raise SystemExit("no episode started running")
                time.sleep(0.1)
            _run(kill)
            cut = {e: got.steps_taken for e in eids if (got := robo.episodes.get(e)).status is EpisodeStatus.RUNNING}
            _run(start)
            restarted = time.monotonic()
            wait_all(robo, eids, t0, timeout)
            if cut:
                break
            say("the kill came after the episode's last step: again")
        else:
            raise SystemExit(f"no episode was running when the worker was killed, in {tries} tries")
        for eid, step in cut.items():
            attempts = [e.data.get("attempt") for e in robo.episodes.follow(eid) if e.status is EpisodeStatus.RUNNING]
            if max(attempts, default=0) < 2:
                raise SystemExit(f"episode {eid}, cut off at step {step}, was not run again: attempts {attempts}")
    say(f"all {n} episodes succeeded, {time.monotonic() - restarted:.1f} s after the restart; cut off midway "
        f"and run again: {', '.join(f'{e} (at step {k})' for e, k in cut.items())}")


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
    ap.add_argument("--restart-midway", nargs=2, metavar=("KILL", "START"))
    ap.add_argument("--consumers", type=int)
    ap.add_argument("--timeout", type=float, default=300)
    args = ap.parse_args()
    if args.consumers:
        consumers(args.consumers, args.timeout)
    elif args.restart_midway:
        restart_midway(*args.restart_midway, args.timeout)
    else:
        run_episode(args.timeout)


if __name__ == "__main__":
    main()
