# A small effort-sensitivity study for the README's report figure (about 10 min on 2 cores):
# pointing with distance + bonus, no effort or DC effort at three weights, 2 seeds each.
study: pointing_effort_quick
task: pointing
model: arm
reward:
  bonus_weight: 8
  distance_kind: exponential
  distance_weight: 1
  effort_model: [zero, dc]
  effort_weight: [0.2, 1, 5]
seeds: 2
train:
  total_timesteps: 300000
  n_envs: 16
  eval_every: 50000
  checkpoint_every: 100000
evaluation:
  episodes: 5
storage: sqlite:///docs.db
artifacts: runs/
