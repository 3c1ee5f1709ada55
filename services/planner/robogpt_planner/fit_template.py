"""Fit the template backend's slot classifiers on ALFRED train and write the shipped parameters.

    python -m robogpt_planner.fit_template [--train data/alfred/alfred_train.jsonl.zst] [--out DIR]

Writes `template_goal.npz` (goal text only) and `template_steps.npz` (goal + step-by-step text).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from robogpt_shared.plan import read_jsonl

from robogpt_planner.settings import PACKAGE_DATA, REPO_DATA
from robogpt_planner.slots import SlotModel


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
        model = SlotModel.fit(records, with_steps=with_steps)
        path = args.out / f"{name}.npz"
        model.save(path)
        print(f"{path}: {model.meta} ({path.stat().st_size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
