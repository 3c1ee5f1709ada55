"""The base every wire model derives from."""

from pydantic import BaseModel, ConfigDict


class Contract(BaseModel):
    """A model that crosses the wire: unknown fields are rejected."""

    model_config = ConfigDict(extra="forbid")
