# The paper's remote-control case study on the MoBL-class arm mobl26 (5 DoF, 26 muscles): distance
# + bonus (w_bonus 1, earned every step the car is parked), distance only, bonus only. 2 seeds;
# one budget and the model's PPO defaults for every configuration. Run and collected by
# benchmarks/paper_tables.py (docs/benchmarks.md, "The paper's tables").
study: paper_mobl26_remote_control
task: remote_control
model: mobl26
reward:
  bonus_weight: [0, 1]
  distance_kind: exponential
  distance_weight: [0, 1]
  effort_model: zero
  effort_weight: 0
exclude:
  - {bonus_weight: 0, distance_weight: 0}   # neither term
seeds: 2
train:
  total_timesteps: 5000000
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
