# Paper family "effort weight sensitivity" for pointing: exponential distance (w=1), bonus 8.
study: pointing_effort_sensitivity
task: pointing
reward:
  bonus_weight: 8
  distance_kind: exponential
  distance_weight: 1
  effort_model: [dc, ctc, jac, ejk]
  effort_weight: [0.1, 0.2, 1, 5, 10]
seeds: 3
train:
  total_timesteps: 1000000
  eval_every: 100000
  checkpoint_every: 100000
