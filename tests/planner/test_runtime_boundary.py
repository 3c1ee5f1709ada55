"""The runtime never imports training code: every module of robogpt_planner outside `training/`
is parsed, and no import of `robogpt_planner.training` may appear in it, at module level or
inside a function, absolute or relative (nor as a string a registry or importlib would import)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import robogpt_planner

PACKAGE = Path(robogpt_planner.__file__).resolve().parent
TRAINING = "robogpt_planner.training"


def _module_name(path: Path) -> str:
    parts = ("robogpt_planner", *path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _runtime_modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py")
                  if "training" not in p.relative_to(PACKAGE).parts and "__pycache__" not in p.parts)


def _is_training(name: str) -> bool:
    return name == TRAINING or name.startswith(TRAINING + ".")


def _resolve(module: str | None, level: int, here: str, is_package: bool) -> str:
    """The absolute name of `from <level dots><module> import ...` written in module `here`."""
    if level == 0:
        return module or ""
    base = here.split(".") if is_package else here.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


def training_imports(source: str, here: str, is_package: bool = False) -> list[str]:
    """Every import of training code in `source`, the text of module `here`, in line order."""
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, f"import {a.name}") for a in node.names if _is_training(a.name)]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(node.module, node.level, here, is_package)
            names = [target] + [f"{target}.{a.name}" for a in node.names]
            if any(_is_training(n) for n in names):
                found.append((node.lineno, f"from {'.' * node.level}{node.module or ''} import "
                                             + ", ".join(a.name for a in node.names)))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _is_training(
                node.value.partition(":")[0]):
            found.append((node.lineno, repr(node.value)))
    return [f"line {n}: {what}" for n, what in sorted(found)]


def test_the_runtime_modules_are_found():
    names = {_module_name(p) for p in _runtime_modules()}
    assert {"robogpt_planner.service", "robogpt_planner.registry", "robogpt_planner.model.predictor",
            "robogpt_planner.backends.robo", "robogpt_planner.inprocess"} <= names
    assert not any(_is_training(n) for n in names)


def test_no_runtime_module_imports_training_code():
    offenders = {}
    for path in _runtime_modules():
        hits = training_imports(path.read_text(encoding="utf-8"), _module_name(path), path.name == "__init__.py")
        if hits:
            offenders[str(path.relative_to(PACKAGE))] = hits
    assert not offenders, f"runtime modules import robogpt_planner.training: {offenders}"


def test_the_check_sees_every_kind_of_import():
    source = (
        "import robogpt_planner.training.train\n"
        "def f():\n    from robogpt_planner.training import evaluate\n"
        "def g():\n    from ..training.dataset import build\n"
        "from robogpt_planner import training\n"
        "TARGET = 'robogpt_planner.training.fit_template:main'\n"
        "from robogpt_planner import model, registry\nimport robogpt_planner.trainingwheels\n"
        "from . import network\n"
    )
    hits = training_imports(source, "robogpt_planner.model.probe")
    assert [h.split(":")[0] for h in hits] == ["line 1", "line 3", "line 5", "line 6", "line 7"]
    assert training_imports("from .training import train\n", "robogpt_planner", is_package=True)
    assert not training_imports("from .training import train\n", "robogpt_planner.model", is_package=True)


def test_serving_loads_no_training_module():
    """The same, at run time: a fresh process that builds the service, warms the template backend,
    plans, and imports the robo model's inference, has loaded nothing of `training`."""
    code = (
        "import asyncio, sys\n"
        "from robogpt_planner.inprocess import InProcessPlannerClient\n"
        "from robogpt_planner.settings import PlannerSettings\n"
        "from robogpt_shared.contracts.planner import PlanRequest\n"
        "import importlib.util\n"
        "if importlib.util.find_spec('torch') and importlib.util.find_spec('transformers'):\n"
        "    import robogpt_planner.backends.robo, robogpt_planner.model.predictor\n"
        "async def main():\n"
        "    s = PlannerSettings(backends=['template', 'hf', 'openai'], default_backend='template')\n"
        "    async with InProcessPlannerClient(settings=s) as c:\n"
        "        await c.warmup()\n"
        "        await c.plan(PlanRequest(instruction='Put a washed apple in the fridge.'))\n"
        "asyncio.run(main())\n"
        "print(sorted(m for m in sys.modules if m.startswith('robogpt_planner.training')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
