# Remote control with the second, intermediate bonus for touching the joystick (G2): distance
# + both bonuses, and both bonuses without any distance term (the joystick distance follows
# the distance weight, so distance_weight 0 removes both distance terms).
study: remote_control_contact_bonus
task: remote_control
model: arm
task_kwargs: {contact_bonus_weight: 1}
reward:
  bonus_weight: 1
  distance_kind: exponential
  distance_weight: [0, 1]
seeds: 3
train:
  total_timesteps: 5000000
  n_envs: 16
  eval_every: 500000
  checkpoint_every: 500000
evaluation:
  episodes: 10
