"""Start and stop the local stack: an embedded (or given) Redis and the five services on loopback.

State lives in the state folder (`ROBOGPT_HOME`, default `./.robogpt`): `stack.json` (pids, ports,
URLs), `logs/<service>.log`, and `redis/` (the embedded Redis's data dir, AOF on, so a restart keeps
episodes). Every child runs in its own session, so `down` can end it and all it started.
"""

from __future__ import annotations

import fcntl
import os
import secrets
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

from robogpt_cli.stack import SERVICES, service_env, worker_env
from robogpt_shared.stack_state import STATE_FILE, ProcessInfo, StackState
from robogpt_shared.kit.settings import INTERNAL_TOKEN_ENV
from robogpt_shared.redis_server import EmbeddedRedis, free_port

def spawn(argv: list[str], env: dict[str, str], log: str) -> int:
    """Start one process of the stack in its own session, output appended to `log`; its pid."""
    with open(log, "ab") as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                env={**os.environ, **env}, start_new_session=True)
    return proc.pid


@contextmanager
def locked(home: Path) -> Iterator[None]:
    """Holds the stack's lock (stack.lock): one reader-writer of stack.json at a time."""
    home.mkdir(parents=True, exist_ok=True)
    with open(home / "stack.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


class StackError(RuntimeError):
    pass


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie child of ours counts as gone
        done, _ = os.waitpid(pid, os.WNOHANG)
        return done == 0
    except ChildProcessError:
        return True


def stop_process_group(pid: int, timeout: float = 10.0, *, group: bool = True) -> None:
    """SIGTERM, then SIGKILL after `timeout`: to the process's whole session (what it started too),
    or with `group=False` to the process alone (one that joined from its user's own session)."""
    kill = os.killpg if group else os.kill
    try:
        kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not pid_alive(pid):
            return
        time.sleep(0.05)
    try:
        kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def choose_ports(base_port: int | None) -> dict[str, int]:
    """Default ports (orchestrator 8000, planner 8001, ...), `base_port + offset`, or free ports (0)."""
    if base_port == 0:
        return {s.name: free_port() for s in SERVICES}
    offset = 0 if base_port is None else base_port - 8000
    return {s.name: s.default_port + offset for s in SERVICES}


def readiness(url: str, timeout: float = 1.0) -> tuple[bool, dict]:
    try:
        r = httpx.get(f"{url}/readyz", timeout=timeout)
    except httpx.HTTPError as exc:
        return False, {"error": type(exc).__name__}
    try:
        body = r.json()
    except ValueError:
        body = {}
    return r.status_code == 200, body


def start_service(
    name: str, *, env: dict[str, str] | None = None, timeout: float = 180.0
) -> tuple[subprocess.Popen, str]:
    """One service on a free loopback port, started as the stack starts it, once its /readyz passes.

    For benchmarks and tools; the caller terminates the process. StackError if it exits or times out.
    """
    spec = next(s for s in SERVICES if s.name == name)
    port = free_port()
    full_env = {**os.environ, f"{spec.env_prefix}HOST": "127.0.0.1", f"{spec.env_prefix}PORT": str(port),
                f"{spec.env_prefix}LOG_LEVEL": "WARNING", **(env or {})}
    proc = subprocess.Popen([sys.executable, "-m", "robogpt_shared.kit.serve", name], env=full_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while not readiness(url, timeout=1.0)[0]:
        if proc.poll() is not None:
            raise StackError(f"{name} exited: {proc.stderr.read().decode(errors='replace')[-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            raise StackError(f"{name} not ready after {timeout:.0f}s")
        time.sleep(0.1)
    return proc, url


def start_stack(
    *,
    home: Path,
    redis_url: str | None,
    base_port: int | None = None,
    timeout: float = 60.0,
    extra_env: dict[str, str] | None = None,
    workers: int = 1,
    on_ready: Callable[[str, float], None] | None = None,
) -> StackState:
    """Start everything and wait until each `/readyz` passes; on failure stop what was started."""
    home.mkdir(parents=True, exist_ok=True)
    existing = StackState.load(home)
    if existing and any(pid_alive(p.pid) for p in existing.processes):
        raise StackError(f"a stack is already running from {home} (robogpt down first)")
    (home / "logs").mkdir(exist_ok=True)
    ports = choose_ports(base_port)
    state = StackState(redis_url=redis_url or "", redis_embedded=redis_url is None,
                       internal_token=os.environ.get(INTERNAL_TOKEN_ENV) or secrets.token_urlsafe(24))
    secret = {INTERNAL_TOKEN_ENV: state.internal_token}
    t0 = time.monotonic()
    try:
        if redis_url is None:
            redis = EmbeddedRedis(data_dir=home / "redis", appendonly=True).start()
            state.redis_url = redis.url
            assert redis.process is not None
            state.processes.append(ProcessInfo("redis", redis.process.pid, redis.url, str(home / "redis" / "redis.log"),
                                               argv=redis.command()))
        hosts = {"_bind": "127.0.0.1", **{s.name: "127.0.0.1" for s in SERVICES}}
        for spec in SERVICES:
            env = {**service_env(spec, hosts=hosts, ports=ports, redis_url=state.redis_url), **secret,
                   **(extra_env or {})}
            log_path = str(home / "logs" / f"{spec.name}.log")
            argv = [sys.executable, "-m", "robogpt_shared.kit.serve", spec.name]
            state.processes.append(ProcessInfo(spec.name, spawn(argv, env, log_path),
                                               f"http://127.0.0.1:{ports[spec.name]}", log_path, argv=argv, env=env))
        with locked(home):
            state.save(home)
        pending = {p.name: p for p in state.processes if p.url.startswith("http")}
        deadline = time.monotonic() + timeout
        while pending:
            for name, info in list(pending.items()):
                if not pid_alive(info.pid):
                    tail = Path(info.log).read_text(errors="replace")[-1500:]
                    raise StackError(f"{name} exited during start-up; log tail:\n{tail}")
                if readiness(info.url, timeout=0.5)[0]:
                    del pending[name]
                    if on_ready:
                        on_ready(name, time.monotonic() - t0)
            if pending and time.monotonic() > deadline:
                raise StackError(f"not ready after {timeout:.0f}s: {', '.join(sorted(pending))} (see {home / 'logs'})")
            if pending:
                time.sleep(0.2)
        for i in range(workers):  # episode workers: started once the services they call are ready
            env = {**worker_env(hosts=hosts, ports=ports, redis_url=state.redis_url), **secret, **(extra_env or {})}
            log_path = str(home / "logs" / f"worker-{i}.log")
            argv = [sys.executable, "-m", "robogpt_cli.main", "worker", "--consumer", f"local-{i}"]
            state.processes.append(ProcessInfo(f"worker-{i}", spawn(argv, env, log_path), "", log_path,
                                               argv=argv, env=env))
        with locked(home):
            state.save(home)
    except BaseException:
        stop_stack(home, state)
        raise
    return state


def start_supervisor(home: Path) -> int:
    """Start the stack's supervisor (robogpt_cli.supervise) in the background and register it."""
    log = str(home / "logs" / "supervisor.log")
    pid = spawn([sys.executable, "-m", "robogpt_cli.supervise", str(home)], {}, log)
    with locked(home):
        state = StackState.load(home)
        if state is None:
            raise StackError(f"no stack in {home}")
        state.processes.append(ProcessInfo("supervisor", pid, "", log))
        state.save(home)
    return pid


def join_stack(home: Path, name: str, pid: int) -> StackState | None:
    """Register a process started by hand (a `robogpt worker`) with the running stack, so that
    `robogpt down` stops it too; the stack's state (URLs, Redis, token), or None without a stack."""
    with locked(home):
        state = StackState.load(home)
        if state is None or not any(pid_alive(p.pid) for p in state.processes):
            return None
        state.processes.append(ProcessInfo(name, pid, "", ""))
        state.save(home)
    return state


def stop_stack(home: Path, state: StackState | None = None) -> list[str]:
    """Stop every process of the stack: its supervisor first (nothing is restarted after), then the
    workers (they call the services), the services, Redis last; returns the names stopped."""
    def current(given: StackState | None) -> StackState | None:
        loaded = StackState.load(home)  # the file, when it is this stack's (the supervisor updates it)
        return loaded if given is None or (loaded and loaded.started_at == given.started_at) else given

    with locked(home):
        state = current(state)
    if state is None:
        return []
    stopped = []
    supervisor = [p for p in state.processes if p.name == "supervisor"]
    for info in supervisor:
        if pid_alive(info.pid):
            stop_process_group(info.pid)
            stopped.append(info.name)
    with locked(home):  # what the supervisor restarted and the workers that joined since
        state = current(state)
        order = sorted((p for p in state.processes if p.name != "supervisor"),
                       key=lambda p: (p.name == "redis", not p.name.startswith("worker")))
        for info in order:
            if pid_alive(info.pid):
                stop_process_group(info.pid, group=bool(info.argv))  # joined by hand: the process alone
                stopped.append(info.name)
        (home / STATE_FILE).unlink(missing_ok=True)
    return stopped
