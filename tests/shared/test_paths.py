"""One rule finds the data folder (robogpt_shared.paths), and no module counts parent folders."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from robogpt_shared.paths import DATA_ENV, data_dir

ROOT = Path(__file__).resolve().parents[2]


def test_the_checkout_data_folder_or_the_variable(monkeypatch, tmp_path):
    monkeypatch.delenv(DATA_ENV, raising=False)
    assert data_dir() == ROOT / "data" and (data_dir() / "alfred_traj").is_dir()
    monkeypatch.setenv(DATA_ENV, str(tmp_path))
    assert data_dir() == tmp_path.resolve()


def test_services_read_the_variable_at_start(tmp_path):
    code = ("from robogpt_shared.alfred import DEFAULT_DIR; from robogpt_orchestrator.settings import REPO_DATA; "
            "print(DEFAULT_DIR, REPO_DATA)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PATH": "/usr/bin:/bin", DATA_ENV: str(tmp_path)}).stdout.split()
    assert out == [str(tmp_path / "alfred_traj"), str(tmp_path)]


def test_no_module_finds_data_by_counting_parent_folders():
    pattern = re.compile(r"parents\[\d\]\s*/\s*[\"']data")
    offenders = [str(p.relative_to(ROOT)) for base in ("shared", "services", "cli")
                 for p in (ROOT / base).rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []
