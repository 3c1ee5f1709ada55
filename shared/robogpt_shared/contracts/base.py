"""The base every wire model derives from."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Contract(BaseModel):
    """A model that crosses the wire: unknown fields are rejected, and so is a float that is NaN or
    +-Infinity, in every float field (tuples and lists of floats included): JSON has no such numbers,
    and one in a stored state (a map's origin, a pose) makes every later read of it fail."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


# The one finite-float type, for a float outside a Contract (Pose, a service's own models).
Finite = Annotated[float, Field(allow_inf_nan=False)]
