"""One way for every service to plug in a backend: a name, where its factory lives, what it needs.

A `Registry` maps names to entries. An entry names its factory as `"package.module:callable"` and
the modules it needs beyond the service's own dependencies; nothing is imported until the backend
is built, so a registry costs nothing to declare. A backend whose modules are not installed stays
listed, with the reason (`status()`, served as `GET /backends`), instead of vanishing; building it
raises `BackendMissing`, and an unregistered name raises `UnknownBackendName`.

    SIMULATORS = Registry("simulator")
    SIMULATORS.register("ai2thor", "robogpt_simulator.backends.thor:ThorSimulator", requires=("ai2thor",))
    SIMULATORS.build("builtin", trajectories_dir=...)

The pattern is habitat-lab's `core/registry.py` and Gymnasium's `envs/registration.py`; one
conformance test (tests/shared/test_backend_registries.py) runs over every entry of every service.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from robogpt_shared.contracts.backends import BackendEntry

T = TypeVar("T")


class UnknownBackendName(ValueError):
    """A name that no entry of the registry has (a configuration error)."""


class BackendMissing(ImportError):
    """A registered backend whose modules are not installed."""


@dataclass(frozen=True)
class Entry:
    name: str
    target: str  # "package.module:callable", imported when first built
    requires: tuple[str, ...] = ()  # importable module names the backend needs
    summary: str = ""

    def missing(self) -> list[str]:
        """The modules in `requires` that cannot be imported here."""
        out = []
        for module in self.requires:
            try:
                found = importlib.util.find_spec(module) is not None
            except (ImportError, ValueError):
                found = False
            if not found:
                out.append(module)
        return out

    def reason(self) -> str | None:
        missing = self.missing()
        return f"not installed: {', '.join(missing)}" if missing else None

    def load(self) -> Callable[..., Any]:
        reason = self.reason()
        if reason:
            raise BackendMissing(f"backend {self.name!r}: {reason}")
        module, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module), attr)


class Registry(Generic[T]):
    """The backends of one service, by name, in registration order."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry] = {}

    def register(self, name: str, target: str, *, requires: tuple[str, ...] = (), summary: str = "") -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} backend {name!r} is registered twice")
        if ":" not in target:
            raise ValueError(f"target {target!r} is not 'module:callable'")
        self._entries[name] = Entry(name, target, tuple(requires), summary)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[Entry]:
        return iter(self._entries.values())

    def names(self) -> list[str]:
        return list(self._entries)

    def entry(self, name: str) -> Entry:
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownBackendName(f"unknown {self.kind} backend {name!r}; known: {', '.join(self._entries)}") from None

    def factory(self, name: str) -> Callable[..., T]:
        return self.entry(name).load()

    def build(self, name: str, *args: Any, **kwargs: Any) -> T:
        return self.factory(name)(*args, **kwargs)

    def status(self) -> list[BackendEntry]:
        return [BackendEntry(name=e.name, installed=not e.missing(), reason=e.reason(), summary=e.summary)
                for e in self._entries.values()]
