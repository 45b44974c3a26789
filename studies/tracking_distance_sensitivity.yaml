# Paper family "distance weight sensitivity" for tracking: bonus 0.5, effort w=1.
study: tracking_distance_sensitivity
task: tracking
reward:
  bonus_weight: 0.5
  distance_kind: exponential
  distance_weight: [0, 0.125, 0.25, 0.5, 1, 8]
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 1000000
  eval_every: 100000
  checkpoint_every: 100000
