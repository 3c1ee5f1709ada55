"""The wire contracts: one module per service, plus the shared plan and episode types.

`load_all()` imports every module, so every error class (and its code) is registered before a
client maps an envelope back to an exception.
"""

from __future__ import annotations

import importlib
import pkgutil
from functools import cache


@cache
def load_all() -> None:
    for info in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{info.name}")
