# The paper's reward-component table of pointing on the MoBL-class arm mobl26 (5 DoF, 26 muscles):
# bonus {0, 8} x distance {none, absolute, squared, exponential}, no effort (7 configurations: all
# but neither). 2 seeds; one budget and the model's PPO defaults for every configuration. Run and
# collected by benchmarks/paper_tables.py (docs/benchmarks.md, "The paper's tables").
study: paper_mobl26_pointing
task: pointing
model: mobl26
reward:
  bonus_weight: [0, 8]
  distance_kind: [absolute, squared, exponential]
  distance_weight: [0, 1]
  effort_model: zero
  effort_weight: 0
exclude:
  - {bonus_weight: 0, distance_weight: 0}   # neither term
seeds: 2
train:
  total_timesteps: 2000000
  eval_every: 250000
  checkpoint_every: 250000
