# The paper's tracking table on the MoBL-class arm mobl26 (5 DoF, 26 muscles): exponential
# distance 1 with bonus {0, 0.5, 8}, no effort. 2 seeds; one budget and the model's PPO defaults
# for every configuration. Run and collected by benchmarks/paper_tables.py (docs/benchmarks.md,
# "The paper's tables"). Budget 2M: learn_core_tasks_mobl26.json has bonus 0.5 >= 0.8
# time inside from 0.82M and 1.13M steps (2 seeds), 0.90-0.92 at 2M.
study: paper_mobl26_tracking
task: tracking
model: mobl26
reward:
  bonus_weight: [0, 0.5, 8]
  distance_kind: exponential
  distance_weight: 1
  effort_model: zero
  effort_weight: 0
seeds: 2
train:
  total_timesteps: 2000000
  eval_every: 250000
  checkpoint_every: 250000
