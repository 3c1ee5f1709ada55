"""Where the project's data folder is, for every service: one rule, never a count of parent folders.

`ROBOGPT_DATA_DIR` when it is set (the Docker image sets /app/data); otherwise the `data/` folder of
the checkout this code runs from: the nearest folder above this file holding `data/alfred_traj`
(an editable install, the tests, the CLI). An installed package outside a checkout needs the
variable; without it, `data_dir()` names the variable in its error.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

DATA_ENV = "ROBOGPT_DATA_DIR"
MARKER = Path("alfred_traj")


class DataDirNotFound(RuntimeError):
    pass


@cache
def _checkout_data() -> Path | None:
    for parent in Path(__file__).resolve().parents:
        if (parent / "data" / MARKER).is_dir():
            return parent / "data"
    return None


def data_dir() -> Path:
    """The project's data folder (see the module's docstring)."""
    given = os.environ.get(DATA_ENV)
    if given:
        return Path(given).expanduser().resolve()
    found = _checkout_data()
    if found is None:
        raise DataDirNotFound(f"no data folder: set {DATA_ENV} (the folder holding alfred_traj/, orchestrator/, ...)")
    return found
