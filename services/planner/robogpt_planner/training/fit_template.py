"""Fit the template backend's slot classifiers on ALFRED train and write the shipped parameters.

    python -m robogpt_planner.training.fit_template [--train data/alfred/alfred_train.jsonl.zst] [--out DIR]

Writes `template_goal.npz` (goal text only) and `template_steps.npz` (goal + step-by-step text),
which `robogpt_planner.slots.SlotModel.load` reads.
"""

from __future__ import annotations

import argparse
import hashlib
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from robogpt_shared.plan import read_jsonl

from robogpt_planner.settings import PACKAGE_DATA, REPO_DATA
from robogpt_planner.slots import (
    FORMAT,
    NONE,
    SLOTS,
    VECTORIZERS,
    SlotHead,
    SlotModel,
    model_text,
    vectorizer,
)


def slot_label(record: Mapping[str, Any], slot: str) -> str:
    value = record.get(slot)
    if slot == "sliced":
        return str(bool(value))
    return str(value) if value else NONE


def fingerprint(records: Sequence[Mapping[str, Any]]) -> str:
    """A short hash of the training texts and labels (which data a shipped model was fitted on)."""
    h = hashlib.sha256()
    for r in records:
        h.update(r["instruction"].encode())
        for s in SLOTS:
            h.update(slot_label(r, s).encode())
    return h.hexdigest()[:16]


def fit_slot_model(records: Sequence[Mapping[str, Any]], *, with_steps: bool, c: float = 0.5) -> SlotModel:
    """The vectorizers and one linear SVM per slot, fitted on ALFRED records (`low_level` read as
    the steps `with_steps`)."""
    from sklearn.svm import LinearSVC

    start = time.perf_counter()
    texts = [model_text(r["instruction"], r.get("low_level") if with_steps else None) for r in records]
    vectorizers = {k: vectorizer(k) for k in VECTORIZERS}
    for v in vectorizers.values():
        v.fit(texts)
    model = SlotModel(vectorizers, {}, {})
    x = model.features(texts)
    for slot in SLOTS:
        y = np.array([slot_label(r, slot) for r in records])
        svm = LinearSVC(C=c, tol=1e-3).fit(x, y)
        coef, intercept = svm.coef_, svm.intercept_
        if coef.shape[0] == 1:  # binary: LinearSVC gives one row for classes_[1]
            coef, intercept = np.vstack([-coef, coef]), np.concatenate([-intercept, intercept])
        model.heads[slot] = SlotHead([str(k) for k in svm.classes_], coef.astype(np.float32), intercept)
    model.meta = {
        "format": FORMAT,
        "with_steps": with_steps,
        "n_train": len(records),
        "train_fingerprint": fingerprint(records),
        "C": c,
        "fit_seconds": round(time.perf_counter() - start, 1),
    }
    return model


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=Path, default=REPO_DATA / "alfred" / "alfred_train.jsonl.zst")
    parser.add_argument("--out", type=Path, default=PACKAGE_DATA)
    parser.add_argument("--only", choices=("template_goal", "template_steps"), help="fit one of the two")
    args = parser.parse_args(argv)
    records = [r for r in read_jsonl(args.train) if r.get("in_oct21_split", True)]
    args.out.mkdir(parents=True, exist_ok=True)
    for name, with_steps in (("template_goal", False), ("template_steps", True)):
        if args.only and name != args.only:
            continue
        model = fit_slot_model(records, with_steps=with_steps)
        path = args.out / f"{name}.npz"
        model.save(path)
        print(f"{path}: {model.meta} ({path.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
