# The demo (`make demo`): the four combinations of bonus and distance on pointing.
# 4 reward configurations (including the no-reward control) x 1 seed, 400k PPO steps each.
study: pointing_quick
task: pointing
model: arm
reward:
  bonus_weight: [0, 8]
  distance_kind: exponential
  distance_weight: [0, 1]
seeds: [0]
train:
  total_timesteps: 400000
  n_envs: 16
  eval_every: 100000
  checkpoint_every: 100000
evaluation:
  episodes: 5
