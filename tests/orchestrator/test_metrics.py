"""ALFRED's aggregate metrics on hand-computed cases."""

from __future__ import annotations

import pytest

from robogpt_shared.contracts.episode import EpisodeMetrics
from robogpt_orchestrator.metrics import aggregate


def m(success, met, total, steps, expert, hlp=None) -> EpisodeMetrics:
    return EpisodeMetrics(success=success, goal_conditions_met=met, goal_conditions_total=total,
                          steps=steps, expert_steps=expert, hlp_correct=hlp)


def test_aggregate_matches_alfred_definitions():
    eps = [
        m(True, 2, 2, 50, 100, True),    # faster than the expert: weight 1
        m(True, 3, 3, 200, 100, True),   # twice as long: weight 0.5
        m(False, 1, 4, 100, 50, False),  # gc 0.25, weight 0.5
    ]
    agg = aggregate(eps)
    assert agg.n == 3
    assert agg.sr == pytest.approx(2 / 3)
    assert agg.gc == pytest.approx((2 + 3 + 1) / (2 + 3 + 4))
    assert agg.plwsr == pytest.approx((1 * 1 * 100 + 1 * 0.5 * 100 + 0) / 250)
    assert agg.plwgc == pytest.approx((1 * 100 + 0.5 * 100 + 0.25 * 0.5 * 50) / 250)
    assert agg.hlp_acc == pytest.approx(2 / 3)
    assert agg.as_dict()["n"] == 3


def test_empty_and_missing_fields():
    assert aggregate([]).n == 0 and aggregate([]).hlp_acc is None
    agg = aggregate([m(False, 0, 1, 10, None)])
    assert agg.plwsr == 0.0 and agg.hlp_acc is None and agg.gc == 0.0
