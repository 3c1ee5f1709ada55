"""`python -m robogpt_shared.kit.serve <service>`: run one service with uvicorn.

Host and port come from the service's own settings (`<PREFIX>HOST`, `<PREFIX>PORT`), so the local
launcher and the compose file start a service the same way, through its environment alone.
"""

from __future__ import annotations

import argparse
import importlib
import types
import typing

import uvicorn

from robogpt_shared.kit.settings import ServiceSettings


def settings_class(create_app: typing.Callable) -> type[ServiceSettings]:
    """The settings type of `create_app(settings: XSettings | None = None)`."""
    hint = typing.get_type_hints(create_app)["settings"]
    for candidate in typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,):
        if isinstance(candidate, type) and issubclass(candidate, ServiceSettings):
            return candidate
    raise TypeError(f"{create_app.__module__}.create_app has no ServiceSettings parameter")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("service", help="planner, perception, replan, simulator or orchestrator")
    args = parser.parse_args(argv)
    module = importlib.import_module(f"robogpt_{args.service}.main")
    settings = settings_class(module.create_app)()
    app = module.create_app(settings)
    uvicorn.run(app, host=settings.host, port=settings.port, log_config=None, access_log=False)


if __name__ == "__main__":
    main()
