"""The dataset card (data/planning/README.md), written from a build report.

The card opens with Hugging Face dataset-card metadata (YAML front matter). It is written here on
every build, so a rebuild keeps it; what depends on the build (the size category, where the
examples come from) is read from the report.
"""

from __future__ import annotations

DESCRIPTIONS = {
    "quantity": "3-5 objects of one type to one receptacle (ALFRED stops at two)",
    "hidden": "the object starts in a closed container (Navigate C, Open C, Pickup X, Close C)",
    "prefix": "environment context that changes the plan (no microwave → stove and pan/pot; no sink → bathtub; "
              "no desk lamp → floor lamp; already sliced → no knife), plus neutral context that changes nothing",
    "compound": "2-3 goals in one instruction; about a third of the parts are real ALFRED train goal sentences",
    "long": "3-5 goals whose plan has 25+ steps",
    "ontology": "single goals of the seven ALFRED types over every pickupable ontology type, also those ALFRED never used",
    "robust": "ALFRED train goals rewritten with typos, lower case, politeness, no punctuation (same plan)",
}


# Hugging Face's size_categories, by upper bound
SIZE_CATEGORIES = ((1_000, "n<1K"), (10_000, "1K<n<10K"), (100_000, "10K<n<100K"), (1_000_000, "100K<n<1M"),
                   (10_000_000, "1M<n<10M"))


def size_category(n: int) -> str:
    return next((name for bound, name in SIZE_CATEGORIES if n < bound), "10M<n<100M")


def front_matter(report: dict) -> list[str]:
    """The YAML front matter: licence, language, task, size, sources. ALFRED's annotations are
    crowd-sourced text; the templated, noisy and self-instruct ones are machine-written; every plan is
    expanded from its program by code."""
    sources = report["sources"]
    derived = sorted({"extended|alfred" for s in sources if s.startswith("alfred")}
                     | {"original" for s in sources if not s.startswith("alfred")})
    writers = sorted({"crowdsourced" for s in sources if s == "alfred"}
                     | {"machine-generated" for s in sources if s != "alfred"})

    def items(key: str, values: list[str]) -> list[str]:
        return [f"{key}:", *(f"- {v}" for v in values)]

    return [
        "---",
        "pretty_name: RoboGPT planning dataset (RoboPlanner)",
        "license: mit",
        *items("language", ["en"]),
        "multilinguality: monolingual",
        *items("task_categories", ["text2text-generation", "robotics"]),
        *items("size_categories", [size_category(report["total"])]),
        *items("source_datasets", derived),
        *items("annotations_creators", ["machine-generated"]),
        *items("language_creators", writers),
        *items("tags", ["alfred", "embodied-ai", "task-planning", "instruction-following"]),
        "---",
        "",
    ]


def render(report: dict, command: str) -> str:
    counts, cand, rej = report["counts"], report["candidates"], report["rejected"]
    alfred_types = sorted(k for k in counts if k not in DESCRIPTIONS)
    lines = [
        *front_matter(report),
        "# Planning dataset (RoboPlanner)",
        "",
        f"Built by `{command}` (seed {report['seed']}); the JSONL is not committed (it is rebuilt in about",
        "three minutes). Output: `data/planning/build/planning.jsonl`, one example per line, loadable with",
        "`datasets.load_dataset(\"json\", data_files=\"data/planning/build/planning.jsonl\")`.",
        "",
        (f"**{report['total']:,} examples.** Validator rejection rate: {report['rejection_rate']:.2%} "
         f"({sum(rej.values()):,} of {sum(cand.values()):,} candidates dropped)."),
        "",
        "## Fields",
        "",
        "| field | meaning |",
        "| --- | --- |",
        "| `id` | ALFRED annotation id + `/goal` or `/steps`, or `<category>/<n>` |",
        "| `category` | ALFRED task type, or one of the new categories below |",
        "| `source` | `alfred`, `alfred+noise`, `template`, `self_instruct` |",
        "| `instruction` | the goal instruction (input) |",
        "| `steps` | step-by-step instructions (input; empty for goal-only) |",
        "| `program` | the goals (robogpt_shared.plan.Goal fields, all present) the plan expands from |",
        "| `plan` | the canonical plan, one `Action Type` string per step (spec/plan.md) |",
        "| `noise` | what a noisy rewrite did (`typo`, `lower`, `polite`, `nopunct`), else null |",
        "",
        "## Counts per category",
        "",
        "| category | examples | candidates | rejected | what |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    for k in alfred_types:
        lines.append(f"| {k} | {counts[k]:,} | {cand.get(k, 0):,} | {rej.get(k, 0):,} | ALFRED train, goal-only + goal with steps |")
    for k, what in DESCRIPTIONS.items():
        if k in cand:
            lines.append(f"| {k} | {counts.get(k, 0):,} | {cand[k]:,} | {rej.get(k, 0):,} | {what} |")
    lines += ["", "## Sources", "", "| source | examples |", "| --- | ---: |"]
    lines += [f"| {k} | {v:,} |" for k, v in sorted(report["sources"].items())]
    lines += [
        "",
        "ALFRED annotations: `data/alfred/alfred_train.jsonl.zst` (MIT, askforalfred/alfred; see data/alfred/README.md).",
        "Templates draw objects and receptacles from the ontology's `scene_object_types` (the real contents of",
        "each ALFRED floor plan) and respect `receptacle_accepts`. ALFRED valid_seen and",
        "`generalization_dev.jsonl` are evaluation sets and are never used here.",
        "",
        "## Validation",
        "",
        "Every example's plan is expanded from its program (robogpt_shared.plan.expand_all) and run through",
        "the symbolic validator (robogpt_planner/plan_validator.py: preconditions and effects of each",
        "action over the ontology), and each goal's requirements are checked on the final state. Failures",
        "are dropped and counted above.",
    ]
    if "self_instruct" not in report["sources"]:
        lines += ["", "The templates draw only combinations the receptacle rules allow, so the validator rejects none",
                  "of them here; it is the filter that matters for self-instruct pairs (not in this build: no",
                  "LLM endpoint was given)."]
    if report.get("top_rejection_reasons"):
        lines += ["", "Most frequent rejection reasons:", ""]
        lines += [f"- {k}: {v}" for k, v in report["top_rejection_reasons"].items()]
    return "\n".join(lines) + "\n"
