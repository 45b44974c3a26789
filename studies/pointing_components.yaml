# Paper family "component combinations" for pointing: bonus, distance (3 kinds) and effort
# (4 models + zero) on and off. Budget scaled to the compact arm model.
study: pointing_components
task: pointing
reward:
  bonus_weight: [0, 8]
  distance_kind: [absolute, squared, exponential]
  distance_weight: [0, 1]
  effort_model: [zero, dc, ctc, jac, ejk]
  effort_weight: 1
seeds: 3
train:
  total_timesteps: 1000000
  eval_every: 100000
  checkpoint_every: 100000
