"""The packages work installed as users install them: built as wheels (`pip wheel --no-deps`),
installed non-editable into a scratch folder, and run from there with no checkout on the path.

The data folder comes from ROBOGPT_DATA_DIR, as the image sets it; the third-party libraries come
from this environment's site-packages (its editable RoboGPT installs are not activated: `-S`).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from robogpt_shared.redis_server import EmbeddedRedis

ROOT = Path(__file__).resolve().parents[2]
PROJECTS = [ROOT / "shared", *sorted((ROOT / "services").iterdir()), ROOT / "cli"]


@pytest.mark.slow
def test_wheels_install_and_every_service_starts_and_finds_its_data(tmp_path):
    wheels, target, sources = tmp_path / "wheels", tmp_path / "site", tmp_path / "src"
    junk = shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    copies = [shutil.copytree(p, sources / p.relative_to(ROOT), ignore=junk) for p in PROJECTS]  # builds write build/
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(wheels), *map(str, copies)], check=True, cwd=tmp_path, capture_output=True)
    built = sorted(p.name for p in wheels.glob("*.whl"))
    assert len(built) == len(PROJECTS), built
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q", "--target",
                    str(target), *map(str, wheels.glob("*.whl"))], check=True, capture_output=True)
    redis = EmbeddedRedis(data_dir=tmp_path / "redis", appendonly=False).start()
    try:
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(tmp_path),
               "PYTHONPATH": os.pathsep.join([str(target), sysconfig.get_paths()["purelib"],
                                              sysconfig.get_paths()["platlib"]]),
               "ROBOGPT_DATA_DIR": str(ROOT / "data"), "HF_HUB_OFFLINE": "1",
               "PERCEPTION_REDIS_URL": redis.url, "ORCHESTRATOR_REDIS_URL": redis.url,
               "ORCHESTRATOR_CHECK_DOWNSTREAM": "false", "SIMULATOR_REDIS_URL": redis.url}
        run = subprocess.run([sys.executable, "-S", str(Path(__file__).with_name("installed_check.py"))],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    finally:
        redis.stop()
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result.pop("robogpt_shared").startswith(str(target)), "imported from the checkout, not the wheel"
    assert result == dict.fromkeys(("simulator", "planner", "perception", "replan", "orchestrator", "cli"), "ok"), result
