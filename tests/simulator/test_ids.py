from robogpt_simulator.geometry3d import fmt_coord, make_object_id, parse_object_id


def test_ai2thor_id_format_matches_alfred_ids():
    # values taken from ALFRED object_poses and the ids its expert actions use
    assert make_object_id("KeyChain", (0.627, 0.7148357, 0.421133816)) == "KeyChain|+00.63|+00.71|+00.42"
    assert fmt_coord(-0.235) == "-00.24"  # half away from zero (C#), not banker's rounding
    assert fmt_coord(-1.965) == "-01.97"
    assert fmt_coord(0.0) == "+00.00"
    assert fmt_coord(-0.002) == "00.00"  # a negative that rounds to zero takes C#'s zero section
    assert fmt_coord(12.3456) == "+12.35"


def test_parse_object_id_with_suffix():
    assert parse_object_id("Sink|-01.90|+00.97|-01.50|SinkBasin") == ("SinkBasin", (-1.9, 0.97, -1.5))
    assert parse_object_id("Apple|+00.10|+00.90|-01.00|AppleSliced_2") == ("AppleSliced", (0.1, 0.9, -1.0))
    assert parse_object_id("Apple|x|y|z") is None
    assert parse_object_id("nope") is None
