# mobl26's remote control under arm's PPO defaults whole (16 x 256, raw observations, std 1,
# [64, 64]), distance + bonus 1, 2 seeds to 5M: does mobl26 learn both pushes there?
study: mobl26_remote_control_arm_defaults
task: remote_control
model: mobl26
reward:
  bonus_weight: 1
  distance_kind: exponential
  distance_weight: 1
  effort_model: zero
  effort_weight: 0
seeds: 2
train:
  total_timesteps: 5000000
  n_envs: 16
  normalize_observations: false
  hyperparameters:
    n_steps: 256
    policy_kwargs: {net_arch: [64, 64], log_std_init: 0.0}
  eval_every: 250000
  checkpoint_every: 250000
evaluation:
  episodes: 10
