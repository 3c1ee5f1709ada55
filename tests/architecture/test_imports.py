"""The layers hold: every import of every module, parsed (module level and inside functions).

- `robogpt_shared` imports no other RoboGPT package;
- a service package (`robogpt_<service>`) imports only itself and `robogpt_shared`;
- only `robogpt_cli`, the composition side, may import every service;
- a service imports no third-party module that its own distribution does not declare (its
  dependencies, optional extras included, and what those depend on in turn).

docs/packages.md draws the same map.
"""

from __future__ import annotations

import ast
import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SERVICES = ("orchestrator", "perception", "planner", "replan", "simulator")
PACKAGES = {"robogpt_shared": ROOT / "shared", **{f"robogpt_{s}": ROOT / "services" / s for s in SERVICES},
            "robogpt_cli": ROOT / "cli"}
ALLOWED = {"robogpt_shared": {"robogpt_shared"}, **{f"robogpt_{s}": {f"robogpt_{s}", "robogpt_shared"} for s in SERVICES},
           "robogpt_cli": set(PACKAGES)}


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, top-level module) of every absolute import in the file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name.split(".")[0]) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module.split(".")[0]))
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            out.append((node.lineno, node.args[0].value.split(".")[0]))
    return out


def modules(package: str) -> list[Path]:
    return sorted((PACKAGES[package] / package).rglob("*.py"))


@pytest.mark.parametrize("package", list(PACKAGES))
def test_a_package_imports_only_the_layers_below_it(package):
    wrong = [f"{p.relative_to(ROOT)}:{line} imports {name}"
             for p in modules(package) for line, name in imports(p)
             if name.startswith("robogpt_") and name not in ALLOWED[package]]
    assert not wrong, "\n".join(wrong)


def _requirement_names(dist: str) -> set[str]:
    names = set()
    for req in metadata.requires(dist) or []:
        names.add(re.split(r"[ ;<>=!~\[(]", req, maxsplit=1)[0].lower().replace("_", "-"))
    return names


def _declared_closure(dist: str) -> set[str]:
    """The distribution, what it declares (extras included), and their dependencies in turn."""
    seen, todo = set(), [dist]
    while todo:
        d = todo.pop().lower().replace("_", "-")
        if d in seen:
            continue
        seen.add(d)
        try:
            todo += sorted(_requirement_names(d))
        except metadata.PackageNotFoundError:
            continue  # an extra that is not installed here: declared all the same
    return seen


@pytest.mark.parametrize("service", SERVICES)
def test_a_service_imports_only_what_it_declares(service):
    providers = metadata.packages_distributions()  # import name -> distributions that provide it
    declared = _declared_closure(f"robogpt-{service}")
    undeclared = []
    for p in modules(f"robogpt_{service}"):
        for line, name in imports(p):
            if name in sys.stdlib_module_names or name.startswith("robogpt_") or name == "__future__":
                continue
            dists = {d.lower().replace("_", "-") for d in providers.get(name, [name])}  # not installed: its name
            if not dists & declared:
                undeclared.append(f"{p.relative_to(ROOT)}:{line} imports {name} "
                                  f"(from {', '.join(sorted(dists))})")
    assert not undeclared, "\n".join(undeclared)


def test_the_rule_sees_imports_inside_functions(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from robogpt_simulator.scene import HELD_OUT\n    import importlib\n"
                 "    importlib.import_module('robogpt_planner.x')\n")
    assert [n for _, n in imports(f)] == ["robogpt_simulator", "importlib", "robogpt_planner"]
