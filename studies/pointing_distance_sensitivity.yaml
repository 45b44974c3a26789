# Paper family "distance weight sensitivity" for pointing: bonus 8, effort w=1.
study: pointing_distance_sensitivity
task: pointing
reward:
  bonus_weight: 8
  distance_kind: exponential
  distance_weight: [0, 0.125, 0.25, 0.5, 1, 8]
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 1000000
  eval_every: 100000
  checkpoint_every: 100000
