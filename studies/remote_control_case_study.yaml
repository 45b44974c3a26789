# The paper's remote-control case study: distance + bonus (w_bonus = 1, earned every step the
# car is parked), distance only, bonus only (and no reward). The distance weight drives both
# distance terms (car-target and fingertip-joystick; task_kwargs joystick_distance_weight
# sets the second one apart). 10 evaluation episodes, as in the paper.
study: remote_control_case_study
task: remote_control
model: arm
reward:
  bonus_weight: [0, 1]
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
