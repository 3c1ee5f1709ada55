"""The shape of a valid action, checked the same way by every backend (a malformed one: InvalidAction)."""

from __future__ import annotations

from robogpt_shared.contracts.simulator import ACTIONS, NAV_ACTIONS, Action, InvalidAction


def check_action(action: Action) -> None:
    name = action.action
    if name not in ACTIONS:
        raise InvalidAction(f"unknown action {name!r}", detail={"actions": list(ACTIONS)})
    if name in NAV_ACTIONS or name == "Stop":
        if any(v is not None for v in (action.object_id, action.receptacle_object_id, action.mask)):
            raise InvalidAction(f"{name} takes no target")
        return
    if name == "PutObject":
        if (action.receptacle_object_id is None) == (action.mask is None):
            raise InvalidAction("PutObject needs exactly one of receptacle_object_id or mask")
        return
    if action.receptacle_object_id is not None:
        raise InvalidAction(f"{name} takes object_id or mask, not receptacle_object_id")
    if (action.object_id is None) == (action.mask is None):
        raise InvalidAction(f"{name} needs exactly one of object_id or mask")
