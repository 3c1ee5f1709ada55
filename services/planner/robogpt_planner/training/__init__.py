"""Offline work on the planner: building the planning dataset, training the models, evaluating.

Nothing here runs in the service: the runtime (`robogpt_planner` outside this package: the
service, the backends, Match, the robo model's inference in `model/`, the template classifiers)
never imports it, and tests/planner/test_runtime_boundary.py keeps it so. What both sides need
(the plan validator, the type names, the program encoding, the weights format) is runtime code
that this package imports.

- `dataset/`: `robogpt data build` (ALFRED + templates + noise + self-instruct, every example
  validated), its card, the held-out multi-goal eval file;
- `train.py`, `train_reader.py`, `examples.py`, `state_cache.py`, `checkpoint.py`:
  `robogpt train planner` (the robo network, the slot readers);
- `lora.py`: `robogpt train planner --lora` (an adapter for the `hf` backend);
- `fit_template.py`: the template backend's classifiers (`python -m robogpt_planner.training.fit_template`);
- `evaluate.py`: HLP ACC of a backend over a JSONL file (`robogpt plan eval`, `robogpt plan match`).
"""
