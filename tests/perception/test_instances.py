"""Instance grouping (connected components of each predicted class) and AP@0.5 on hand-made frames."""

import numpy as np
import pytest

pytest.importorskip("scipy", reason="instance grouping uses scipy.ndimage")

from robogpt_perception.learned.instances import MIN_PIXELS, APAccumulator, components


def frame():
    """Two objects of class 3 (instances 1, 2) apart, one of class 5 (instance 3), a tiny one of class 3 (4)."""
    labels = np.zeros((40, 40), dtype=np.int64)
    ids = np.zeros((40, 40), dtype=np.int32)
    labels[2:10, 2:10], ids[2:10, 2:10] = 3, 1
    labels[20:30, 20:30], ids[20:30, 20:30] = 3, 2
    labels[2:10, 25:35], ids[2:10, 25:35] = 5, 3
    labels[35:37, 2:4], ids[35:37, 2:4] = 3, 4  # 4 pixels: under MIN_PIXELS
    return labels, ids


def test_components_split_a_class_into_its_blobs_and_drop_specks():
    labels, _ = frame()
    ids, found = components(labels, np.full(labels.shape, 0.8))
    assert sorted(c for c, _, _ in found) == [3, 3, 5]
    assert all(score == pytest.approx(0.8) for _, score, _ in found)
    assert {n for _, _, n in found} == {64, 100, 80}
    assert ids[36, 3] == 0 and ids[5, 5] != ids[25, 25] and ids[5, 5] > 0
    assert MIN_PIXELS > 4


def test_ap_is_one_for_the_truth_and_zero_for_the_wrong_type():
    labels, gt_ids = frame()
    acc = APAccumulator()
    acc.add(*components(labels, np.ones(labels.shape)), gt_ids, labels)
    mean, per_class = acc.result()
    assert mean == pytest.approx(1.0) and per_class == {3: pytest.approx(1.0), 5: pytest.approx(1.0)}
    wrong = np.where(labels == 5, 4, labels)  # class 5 predicted as 4
    acc = APAccumulator()
    acc.add(*components(wrong, np.ones(labels.shape)), gt_ids, labels)
    mean, per_class = acc.result()
    assert per_class[5] == 0.0 and per_class[3] == pytest.approx(1.0) and 4 not in per_class


def test_touching_objects_of_one_type_cost_a_miss_and_low_scores_rank_last():
    labels = np.zeros((20, 40), dtype=np.int64)
    gt_ids = np.zeros((20, 40), dtype=np.int32)
    for k in range(3):  # three touching objects of one type: one component of 300 px, IoU 1/3 with each
        labels[5:15, 5 + 10 * k:15 + 10 * k], gt_ids[5:15, 5 + 10 * k:15 + 10 * k] = 2, k + 1
    acc = APAccumulator()
    acc.add(*components(labels, np.ones(labels.shape)), gt_ids, labels)
    assert acc.result()[1][2] == 0.0
    # a false positive scored below a true positive leaves AP at 1; scored above, it halves the first step
    labels2, gt2 = frame()
    fp = labels2.copy()
    fp[30:38, 30:38] = 5
    conf = np.ones(fp.shape)
    conf[30:38, 30:38] = 0.1
    acc = APAccumulator()
    acc.add(*components(fp, conf), gt2, labels2)
    assert acc.result()[1][5] == pytest.approx(1.0)
    conf[30:38, 30:38] = 1.0
    conf[2:10, 25:35] = 0.5
    acc = APAccumulator()
    acc.add(*components(fp, conf), gt2, labels2)
    assert acc.result()[1][5] == pytest.approx(0.5)
