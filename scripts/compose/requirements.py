"""The third-party requirements of RoboGPT's packages, read from their pyproject.toml files.

    python requirements.py ./shared "./services/planner[ml]" ./cli   > requirements.txt

The Dockerfile installs these in a layer of their own, before it copies any code: a code change
then rebuilds only the `pip install --no-deps` of the packages themselves, not their dependencies.
Requirements on RoboGPT's own packages (robogpt-*) are left out, since they are installed from the
tree; the extras named in brackets are followed, and so are robogpt-* packages' own extras
(`robogpt-planner[ml]`), as long as those packages are among the arguments.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

_SPEC = re.compile(r"^(?P<path>[^\[]+)(?:\[(?P<extras>[^\]]*)\])?$")
_NAME = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?")


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def requirements(specs: list[str], root: Path = Path(".")) -> list[str]:
    """The requirements of the packages at `specs` (paths under `root`, with optional [extras])."""
    projects: dict[str, dict] = {}
    wanted: dict[str, set[str]] = {}
    for spec in specs:
        m = _SPEC.match(spec)
        if m is None:
            raise SystemExit(f"not a package spec: {spec!r}")
        project = tomllib.loads((root / m["path"] / "pyproject.toml").read_text())["project"]
        name = _norm(project["name"])
        projects[name] = project
        wanted.setdefault(name, set()).update(e.strip() for e in (m["extras"] or "").split(",") if e.strip())
    out: list[str] = []
    done: set[tuple[str, str]] = set()
    todo = [(name, extra) for name, extras in wanted.items() for extra in ["", *sorted(extras)]]
    while todo:
        name, extra = todo.pop(0)
        if (name, extra) in done:
            continue
        done.add((name, extra))
        project = projects[name]
        reqs = project.get("dependencies", []) if not extra else project.get("optional-dependencies", {})[extra]
        for req in reqs:
            m = _NAME.match(req)
            dep = _norm(m[1])
            if dep.startswith("robogpt-"):
                if dep not in projects:
                    raise SystemExit(f"{name} needs {dep}, which is not among the arguments")
                todo += [(dep, "")] + [(dep, e.strip()) for e in (m[2] or "").split(",") if e.strip()]
            elif req not in out:
                out.append(req)
    return out


if __name__ == "__main__":
    print("\n".join(requirements(sys.argv[1:])))
