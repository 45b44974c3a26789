# The paper's whole reward space, searched by random and TPE search in
# benchmarks/tuner_efficiency.py (which sets study, task, search, seeds, budget, train,
# evaluation, storage and artifacts per task and repetition; the values below make the file a
# valid sweep of its own: `sweeper validate benchmarks/tuner_space.yaml`).
# zero_or_loguniform: 0 (the term left out) half of the time, else log-uniform in [a, b].
study: tuner_space
task: pointing
model: arm
search: random
budget: 8
reward:
  bonus_weight: {zero_or_loguniform: [0.1, 50]}
  distance_kind: {choice: [absolute, squared, exponential]}
  distance_weight: {zero_or_loguniform: [0.05, 2]}
  effort_model: {choice: [zero, dc, ctc, jac, ejk]}
  effort_weight: {loguniform: [0.01, 20]}
