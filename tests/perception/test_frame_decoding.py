"""Frame payloads: whatever arrives, decoding answers a Frame or a 4xx ServiceError, never a crash."""

import base64

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from robogpt_perception.frames import decode_frame
from robogpt_perception.synthetic import Box, frame_payload
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import FrameRequest
from robogpt_shared.kit.errors import ServiceError

BASE = frame_payload(g.Pose(x=0, z=0, horizon=30), [Box(3, "DiningTable", (-1, 0, 1.4), (0, 0.7, 2.2))], 0)
payloads = st.one_of(
    st.text(max_size=64),
    st.binary(max_size=256).map(lambda b: base64.b64encode(b).decode()),
    st.binary(max_size=64).map(lambda b: base64.b64encode(b"\x89PNG\r\n\x1a\n" + b).decode()),
    st.sampled_from([BASE["rgb"], BASE["depth"], BASE["segmentation"]]),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(["rgb", "depth", "segmentation"]), value=payloads,
       width=st.sampled_from([300, 299, 64]))
def test_garbage_payloads_are_4xx(field, value, width):
    req = FrameRequest.model_validate({**BASE, field: value, "width": width})
    try:
        frame = decode_frame(req)
    except ServiceError as exc:
        assert 400 <= exc.status < 500 and exc.code != "internal_error"
    else:  # only a well-formed frame of the declared size gets through
        assert frame.rgb.shape == (req.height, req.width, 3)
        assert frame.depth.shape == frame.segmentation.shape == (req.height, req.width)
        assert np.isfinite(frame.depth).all()


def test_the_base_frame_decodes_exactly():
    frame = decode_frame(FrameRequest.model_validate(BASE))
    assert frame.instances[3] == ("DiningTable", "DiningTable|3")
    assert frame.instances[1] == (None, None)  # "Floor" is not an ontology type: structure only
    assert frame.depth.dtype == np.float32 and frame.depth.max() > 0
